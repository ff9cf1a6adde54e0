// `photometric`: the baseline of eqs. (4)-(6), the image itself compared pixel by pixel (SSD).
#include "hbvs/feature.h"
#include "hbvs/image_ops.h"

namespace hbvs
{
namespace features
{
namespace
{
/// One row of the photometric interaction matrix, eq. (6): L_I = -(I_x Lx + I_y Ly) at the
/// normalised point (x, y) with inverse depth iz, for I_x, I_y in gray levels per normalised unit.
inline void photometricRow(double ix, double iy, double x, double y, double iz, double l[6])
{
  l[0] = ix * iz;
  l[1] = iy * iz;
  l[2] = -(ix * x + iy * y) * iz;
  l[3] = -ix * x * y - iy * (1.0 + y * y);
  l[4] = ix * (1.0 + x * x) + iy * x * y;
  l[5] = -ix * y + iy * x;
}

/// Photometric visual servoing, eqs. (4)-(6): e = I - I* over the usable image,
/// L_I = -(I_x Lx + I_y Ly); the control law needs only H = L^T L and L^T e, accumulated directly.
class PhotometricFeature : public Feature
{
public:
  PhotometricFeature(const FeatureParams& p, const CameraIntrinsics& cam) : Feature(p, cam)
  {
    border_ = featureBorder(params_, level_);
    const CameraIntrinsics& w = work_;
    (void)cam;
    cells_ = cellGrid(w.width, w.height, params_.grid_rows, params_.grid_cols, 0.0, border_);
    xs_.resize(w.width);
    for (int u = 0; u < w.width; ++u)
      xs_[u] = (u - w.cx) / w.fx;
  }
  int size() const override { return static_cast<int>(cells_.size()); }
  const std::vector<cv::Rect>& cells() const override { return cells_; }

  void loadDesired(const cv::Mat& image) override
  {
    gaussianBlur(workImage(image), desired_, work_sigma_, tmp_, kernel_);
    centralDiff(desired_, du_, dv_);
    textured_ = 0;
    for (const cv::Rect& rc : cells_)
    {
      double sum = 0.0;
      for (int r = rc.y; r < rc.y + rc.height; ++r)
      {
        const float* gu = du_.ptr<float>(r);
        const float* gv = dv_.ptr<float>(r);
        for (int c = rc.x; c < rc.x + rc.width; ++c)
          sum += std::sqrt(static_cast<double>(gu[c]) * gu[c] + static_cast<double>(gv[c]) * gv[c]);
      }
      textured_ += sum / rc.area() >= kMinCellTexture;
    }
  }

  void computeFeature(const cv::Mat& image, FeatureResult& out) override
  {
    gaussianBlur(workImage(image), gray_, work_sigma_, tmp_, kernel_);
    centralDiff(gray_, du_, dv_);
    const int n = size();
    out.error.resize(n);
    out.L.resize(0, 6);
    out.valid_cells = textured_;
    double acc[27] = {0};  // 21 of H (upper triangle, row-major), 6 of g
    double sse = 0.0;
    long count = 0;
    const double iz = 1.0 / params_.depth, fx = work_.fx, fy = work_.fy;
    for (int k = 0; k < n; ++k)
    {
      const cv::Rect& rc = cells_[k];
      double cell_sse = 0.0;
      for (int r = rc.y; r < rc.y + rc.height; ++r)
      {
        const float* I = gray_.ptr<float>(r);
        const float* Is = desired_.ptr<float>(r);
        const float* gu = du_.ptr<float>(r);
        const float* gv = dv_.ptr<float>(r);
        const float* zr = iz_.empty() ? nullptr : iz_.ptr<float>(r);  // Feature::setDepth
        const double y = (r - work_.cy) / fy;
        for (int c = rc.x; c < rc.x + rc.width; ++c)
        {
          const double e = static_cast<double>(I[c]) - Is[c];
          const double ix = fx * gu[c], iy = fy * gv[c], x = xs_[c];
          double l[6];
          photometricRow(ix, iy, x, y, zr ? zr[c] : iz, l);
          int q = 0;
          for (int i = 0; i < 6; ++i)
          {
            for (int j = i; j < 6; ++j)
              acc[q++] += l[i] * l[j];
          }
          for (int i = 0; i < 6; ++i)
            acc[21 + i] += l[i] * e;
          cell_sse += e * e;
        }
      }
      const double npx = static_cast<double>(rc.area());
      out.error[k] = cell_sse / npx;
      sse += cell_sse;
      count += rc.area();
    }
    // Normalised by the pixel count: the law of eq. (5) is invariant to a common scale of H and g.
    const double inv = 1.0 / static_cast<double>(count);
    int q = 0;
    for (int i = 0; i < 6; ++i)
    {
      for (int j = i; j < 6; ++j)
        out.H(i, j) = out.H(j, i) = acc[q++] * inv;
      out.g[i] = acc[21 + i] * inv;
    }
    out.cost = sse * inv;
    out.residual = out.cost;  // H and g are normalised by the pixel count too
    out.error_is_residual = false;
  }

private:
  int border_ = 0;
  int textured_ = 0;  // cells of the desired image with texture (kMinCellTexture)
  std::vector<cv::Rect> cells_;
  std::vector<double> xs_;
  std::vector<float> kernel_;
  cv::Mat tmp_, gray_, desired_, du_, dv_;
};
}  // namespace

std::unique_ptr<Feature> createPhotometric(const FeatureParams& params, const CameraIntrinsics& camera)
{
  return std::make_unique<PhotometricFeature>(params, camera);
}
}  // namespace features

void photometricFull(const FeatureParams& params, const CameraIntrinsics& camera, const cv::Mat& image,
                     const cv::Mat& desired, Eigen::VectorXd& e, Eigen::MatrixXd& L)
{
  if (pyramidLevel(params, camera.width, camera.height) != 0)
    throw std::invalid_argument("photometricFull works at full resolution: set pyramid_level = 0");
  cv::Mat a, b, ga, gb, tmp, du, dv;
  std::vector<float> kernel;
  toGrayFloat(image, a);
  toGrayFloat(desired, b);
  gaussianBlur(a, ga, params.effectiveBlur(), tmp, kernel);
  gaussianBlur(b, gb, params.effectiveBlur(), tmp, kernel);
  centralDiff(ga, du, dv);
  const int border = featureBorder(params, 0);
  const int W = camera.width - 2 * border, H = camera.height - 2 * border;
  e.resize(static_cast<long>(W) * H);
  L.resize(static_cast<long>(W) * H, 6);
  const double iz = 1.0 / params.depth;
  long k = 0;
  for (int r = border; r < camera.height - border; ++r)
  {
    const double y = (r - camera.cy) / camera.fy;
    for (int c = border; c < camera.width - border; ++c, ++k)
    {
      const double x = (c - camera.cx) / camera.fx;
      const double ix = camera.fx * du.at<float>(r, c), iy = camera.fy * dv.at<float>(r, c);
      e[k] = static_cast<double>(ga.at<float>(r, c)) - gb.at<float>(r, c);
      double l[6];
      features::photometricRow(ix, iy, x, y, iz, l);
      for (int j = 0; j < 6; ++j)
        L(k, j) = l[j];
    }
  }
}
}  // namespace hbvs
