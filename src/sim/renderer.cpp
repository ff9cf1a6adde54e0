// The planar-scene renderer and its image effects. Hand-written, not cv::warpPerspective: OpenCV's
// warp rounds sub-pixel positions to 1/32 px, which near the goal is the size of the final errors.
#include "hbvs/sim/renderer.h"
#include "hbvs/image_ops.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <stdexcept>

namespace hbvs
{
void Renderer::renderRadiance(const Scene& scene, const CameraIntrinsics& cam, const Pose& T_world_cam)
{
  const int W = cam.width, H = cam.height;
  rad_.create(H, W, CV_32FC3);
  zbuf_.create(H, W, CV_32FC1);
  rad_.setTo(scene.background);
  zbuf_.setTo(0.f);
  const Eigen::Matrix3d K = cam.K(), Kinv = K.inverse();
  const Pose T_cam_world = T_world_cam.inverse();
  for (const Plane& pl : scene.planes)
  {
    const Pose T = T_cam_world * pl.T_world_plane;
    const Eigen::Matrix3d R = T.linear();
    const Eigen::Vector3d t = T.translation();
    const int tw = pl.texture.cols, th = pl.texture.rows;
    const int TW = tw * pl.repeat_x, TH = th * pl.repeat_y;  // the tiled texture's size
    const double ku = pl.width / TW, kv = pl.height / TH;
    // Texture pixel (s, q) -> camera point A (s, q, 1): plane-induced homography K A.
    Eigen::Matrix3d A;
    A.col(0) = R.col(0) * ku;
    A.col(1) = R.col(1) * kv;
    A.col(2) = t + R.col(0) * (0.5 * ku - 0.5 * pl.width) + R.col(1) * (0.5 * kv - 0.5 * pl.height);
    const Eigen::Matrix3d KA = K * A;
    if (std::fabs(KA.determinant()) < 1e-12)
      continue;  // seen edge-on
    const Eigen::Matrix3d G = KA.inverse();
    // Inverse depth along pixel rays: 1/Z = n . K^-1 (u, v, 1) / (n . t), linear in (u, v).
    const Eigen::Vector3d nrm = R.col(2);
    const double nt = nrm.dot(t);
    if (std::fabs(nt) < 1e-12)
      continue;  // the camera centre lies on the plane
    const Eigen::Vector3d iz = (Kinv.transpose() * nrm) / nt;
    // Only the plane's image bounding box needs visiting when all its corners are in front.
    int u0 = 0, u1 = W, v0 = 0, v1 = H;
    {
      bool front = true;
      double bu0 = 1e18, bu1 = -1e18, bv0 = 1e18, bv1 = -1e18;
      for (int c = 0; c < 4; ++c)
      {
        const Eigen::Vector3d P = A * Eigen::Vector3d((c & 1) ? TW - 0.5 : -0.5, (c & 2) ? TH - 0.5 : -0.5, 1.0);
        if (!(P.z() > 1e-6))
        {
          front = false;
          break;
        }
        const Eigen::Vector3d p = K * P;
        bu0 = std::min(bu0, p.x() / p.z());
        bu1 = std::max(bu1, p.x() / p.z());
        bv0 = std::min(bv0, p.y() / p.z());
        bv1 = std::max(bv1, p.y() / p.z());
      }
      if (front)
      {
        u0 = std::max(0, static_cast<int>(std::floor(bu0)) - 1);
        u1 = std::min(W, static_cast<int>(std::ceil(bu1)) + 2);
        v0 = std::max(0, static_cast<int>(std::floor(bv0)) - 1);
        v1 = std::min(H, static_cast<int>(std::ceil(bv1)) + 2);
      }
    }
    const bool tiled = pl.repeat_x > 1 || pl.repeat_y > 1;
    const float smax = TW - 1, qmax = TH - 1;
    for (int v = v0; v < v1; ++v)
    {
      float* out = rad_.ptr<float>(v);
      float* zb = zbuf_.ptr<float>(v);
      double hx = G(0, 0) * u0 + G(0, 1) * v + G(0, 2), hy = G(1, 0) * u0 + G(1, 1) * v + G(1, 2),
             hw = G(2, 0) * u0 + G(2, 1) * v + G(2, 2);
      double izv = iz[0] * u0 + iz[1] * v + iz[2];
      for (int u = u0; u < u1; ++u, hx += G(0, 0), hy += G(1, 0), hw += G(2, 0), izv += iz[0])
      {
        if (!(izv > 0.0))
          continue;  // behind the camera
        const float z = static_cast<float>(1.0 / izv);
        if (zb[u] > 0.f && zb[u] <= z)
          continue;  // a nearer plane already drew here
        const double inv = 1.0 / hw;
        const float s = static_cast<float>(hx * inv), q = static_cast<float>(hy * inv);
        if (!(s >= -0.5f && s <= smax + 0.5f && q >= -0.5f && q <= qmax + 0.5f))
          continue;
        const float sc = std::min(std::max(s, 0.f), smax), qc = std::min(std::max(q, 0.f), qmax);
        int s0 = static_cast<int>(sc), q0 = static_cast<int>(qc);
        int s1, q1;
        float a, b;
        if (tiled)
        {
          a = sc - s0;
          b = qc - q0;
          s0 %= tw;
          q0 %= th;
          s1 = (s0 + 1) % tw;  // bilinear across the tile seam wraps
          q1 = (q0 + 1) % th;
        }
        else
        {
          s0 = std::min(s0, tw - 2);
          q0 = std::min(q0, th - 2);
          a = sc - s0;
          b = qc - q0;
          s1 = s0 + 1;
          q1 = q0 + 1;
        }
        const float* t00 = pl.texture.ptr<float>(q0) + 3 * s0;
        const float* t01 = pl.texture.ptr<float>(q0) + 3 * s1;
        const float* t10 = pl.texture.ptr<float>(q1) + 3 * s0;
        const float* t11 = pl.texture.ptr<float>(q1) + 3 * s1;
        const float w00 = (1 - a) * (1 - b), w01 = a * (1 - b), w10 = (1 - a) * b, w11 = a * b;
        for (int k = 0; k < 3; ++k)
          out[3 * u + k] = w00 * t00[k] + w01 * t01[k] + w10 * t10[k] + w11 * t11[k];
        zb[u] = z;
      }
    }
  }
}

void Renderer::convert(int type, cv::Mat& out) const
{
  switch (type)
  {
    case CV_32FC3:
      rad_.copyTo(out);
      break;
    case CV_8UC3:
      rad_.convertTo(out, CV_8UC3);  // rounds and saturates to 0..255
      break;
    case CV_32FC1:
      toGrayFloat(rad_, out);  // the features' own BGR -> gray weights
      break;
    case CV_8UC1:
    {
      out.create(rad_.rows, rad_.cols, type);
      for (int r = 0; r < rad_.rows; ++r)
      {
        const float* p = rad_.ptr<float>(r);
        uchar* o = out.ptr<uchar>(r);
        for (int c = 0; c < rad_.cols; ++c)
          o[c] = cv::saturate_cast<uchar>(0.114f * p[3 * c] + 0.587f * p[3 * c + 1] + 0.299f * p[3 * c + 2]);
      }
      break;
    }
    default:
      throw std::invalid_argument("render: output type must be CV_8UC1, CV_8UC3, CV_32FC1 or CV_32FC3");
  }
}

void Renderer::render(const Scene& scene, const CameraIntrinsics& cam, const Pose& T_world_cam, int type, cv::Mat& out)
{
  cam.validate();
  renderRadiance(scene, cam, T_world_cam);
  convert(type, out);
}

void Renderer::render(const Scene& scene, const CameraIntrinsics& cam, const Pose& T_world_cam, int type, cv::Mat& out,
                      const ImageEffects& fx, double t, std::mt19937& rng)
{
  cam.validate();
  if (!(fx.illumination >= 0.0) || !(fx.noise_sigma >= 0.0))
    throw std::invalid_argument("image effects: illumination and noise_sigma must be >= 0");
  renderRadiance(scene, cam, T_world_cam);
  if (fx.illumination != 1.0)
    rad_ *= fx.illumination;
  if (fx.occluder)
  {
    const int W = cam.width, H = cam.height;
    const double span = 1.0 + fx.occluder_rect.width;  // crosses the view, then starts over
    double x0 = fx.occluder_rect.x + fx.occluder_speed * t;
    x0 = std::fmod(x0 + fx.occluder_rect.width, span);
    if (x0 < 0)
      x0 += span;
    x0 -= fx.occluder_rect.width;
    const cv::Rect box(static_cast<int>(std::lround(x0 * W)), static_cast<int>(std::lround(fx.occluder_rect.y * H)),
                       std::max(1, static_cast<int>(std::lround(fx.occluder_rect.width * W))),
                       std::max(1, static_cast<int>(std::lround(fx.occluder_rect.height * H))));
    const cv::Rect vis = box & cv::Rect(0, 0, W, H);
    if (vis.area() > 0)
    {
      if (fx.occluder_texture.empty())
        rad_(vis).setTo(cv::Scalar(90, 60, 160) * fx.illumination);
      else
      {
        cv::Mat tex;
        cv::resize(fx.occluder_texture, tex, box.size(), 0, 0, cv::INTER_LINEAR);
        cv::Mat part = tex(cv::Rect(vis.x - box.x, vis.y - box.y, vis.width, vis.height)) * fx.illumination;
        part.copyTo(rad_(vis));
      }
    }
  }
  if (fx.noise_sigma > 0.0)
  {
    std::normal_distribution<float> n(0.f, static_cast<float>(fx.noise_sigma));
    for (int r = 0; r < rad_.rows; ++r)
    {
      float* p = rad_.ptr<float>(r);
      for (int c = 0; c < rad_.cols * 3; ++c)
        p[c] += n(rng);
    }
  }
  if (type == CV_32FC1 || type == CV_32FC3)
    cv::max(cv::min(rad_, 255.0), 0.0, rad_);
  convert(type, out);
}

bool projectPoint(const CameraIntrinsics& cam, const Pose& T_world_cam, const Eigen::Vector3d& p_world,
                  Eigen::Vector2d& uv)
{
  const Eigen::Vector3d p = T_world_cam.inverse() * p_world;
  if (!(p.z() > 0.0))
    return false;
  uv << cam.fx * p.x() / p.z() + cam.cx, cam.fy * p.y() / p.z() + cam.cy;
  return true;
}
}  // namespace hbvs
