// The planar-scene renderer and its image effects. Hand-written, not cv::warpPerspective: OpenCV's
// warp rounds sub-pixel positions to 1/32 px, which near the goal is the size of the final errors.
#include "hbvs/sim/renderer.h"
#include "hbvs/image_ops.h"
#include "hbvs/wide_loops.h"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace hbvs
{
namespace
{
// Texel positions (s, q) and depths z of the pixels u0 .. u1-1 of a row, from the homography's
// row (hx + gx u, hy + gy u, hw + gw u) = (s, q, 1) / z; z <= 0 or not finite: behind the
// camera or at infinity. Independent per pixel: vectorised, divisions included (exact in IEEE
// arithmetic, so the AVX2 version gives the same bits).
HBVS_WIDE_LOOPS void texelRow(int u0, int u1, double hx, double hy, double hw, double gx, double gy, double gw,
                              float* __restrict sr, float* __restrict qr, float* __restrict zr)
{
  for (int u = u0; u < u1; ++u)
  {
    const double inv = 1.0 / (hw + gw * u);
    zr[u] = static_cast<float>(inv);
    sr[u] = static_cast<float>((hx + gx * u) * inv);
    qr[u] = static_cast<float>((hy + gy * u) * inv);
  }
}
}  // namespace

void Renderer::renderRadiance(const Scene& scene, const CameraIntrinsics& cam, const Pose& T_world_cam)
{
  const int W = cam.width, H = cam.height;
  rad_.create(H, W, CV_32FC3);
  zbuf_.create(H, W, CV_32FC1);
  for (int v = 0; v < H; ++v)  // 0: no plane yet; the background is filled in at the end, where it stays 0
    std::fill(zbuf_.ptr<float>(v), zbuf_.ptr<float>(v) + W, 0.f);  // (cv::Mat::setTo allocates)
  covered_.assign(H, 0);  // per row: pixels a plane drew
  const Eigen::Matrix3d K = cam.K();
  const Pose T_cam_world = T_world_cam.inverse();
  for (const Plane& pl : scene.planes)
  {
    const cv::Mat& tex = pl.texture;
    if (tex.type() != CV_32FC3 || tex.cols < 2 || tex.rows < 2)
      throw std::invalid_argument("render: plane textures must be CV_32FC3, at least 2x2 texels");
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
    // The camera centre on the plane: the plane is seen edge-on (its image is a line).
    if (std::fabs(R.col(2).dot(t)) < 1e-12)
      continue;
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
    // Texel (s, q) of a pixel inside the texture, one bin away from its last row and column: the
    // common case, with no clamping. The rest (the half-texel fringe, tile seams) takes `edge`.
    auto edge = [&](float s, float q, int& s0, int& q0, int& s1, int& q1, float& a, float& b) {
      if (!(s >= -0.5f && s <= smax + 0.5f && q >= -0.5f && q <= qmax + 0.5f))
        return false;
      const float sc = std::min(std::max(s, 0.f), smax), qc = std::min(std::max(q, 0.f), qmax);
      s0 = static_cast<int>(sc);
      q0 = static_cast<int>(qc);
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
      return true;
    };
    // The fast path reads each texel as 4 floats (its BGR and the next texel's B, unused), so it
    // keeps one texel away from the last column: every read stays inside the texel's row.
    const float sfast = tiled ? 0.f : tw - 2.f, qfast = tiled ? 0.f : th - 1.f;
    const uchar* tdata = tex.data;
    const size_t tstep = tex.step;
    srow_.resize(W);
    qrow_.resize(W);
    zrow_.resize(W);
    float* __restrict sr = srow_.data();
    float* __restrict qr = qrow_.data();
    float* __restrict zr = zrow_.data();
    const double gx = G(0, 0), gy = G(1, 0), gw = G(2, 0);
    for (int v = v0; v < v1; ++v)
    {
      float* __restrict out = rad_.ptr<float>(v);
      float* __restrict zb = zbuf_.ptr<float>(v);
      // G (u, v, 1) = (s, q, 1) / Z: the third coordinate is the inverse depth of the pixel's ray.
      // First the texel positions and depths of the whole row (independent, vectorised divisions),
      // then the texture reads.
      const double hx = G(0, 1) * v + G(0, 2), hy = G(1, 1) * v + G(1, 2), hw = G(2, 1) * v + G(2, 2);
      texelRow(u0, u1, hx, hy, hw, gx, gy, gw, sr, qr, zr);
      int drawn = 0;
      for (int u = u0; u < u1; ++u)
      {
        const float z = zr[u];
        if (!(z > 0.f && z < std::numeric_limits<float>::infinity()))
          continue;  // behind the camera, or the ray parallel to the plane
        if (zb[u] > 0.f && zb[u] <= z)
          continue;  // a nearer plane already drew here
        const float s = sr[u], q = qr[u];
        if (s >= 0.f && q >= 0.f && s < sfast && q < qfast)
        {
          const int s0 = static_cast<int>(s), q0 = static_cast<int>(q);
          const float* r0 = reinterpret_cast<const float*>(tdata + q0 * tstep) + 3 * s0;
          const float* r1 = reinterpret_cast<const float*>(tdata + (q0 + 1) * tstep) + 3 * s0;
          // one 4-lane expression per texel
          const cv::v_float32x4 wa = cv::v_setall_f32(s - s0), wb = cv::v_setall_f32(q - q0);
          const cv::v_float32x4 t00 = cv::v_load(r0), t01 = cv::v_load(r0 + 3);
          const cv::v_float32x4 t10 = cv::v_load(r1), t11 = cv::v_load(r1 + 3);
          const cv::v_float32x4 top = t00 + (t01 - t00) * wa, bottom = t10 + (t11 - t10) * wa;
          float o[4];
          cv::v_store(o, top + (bottom - top) * wb);
          out[3 * u] = o[0];
          out[3 * u + 1] = o[1];
          out[3 * u + 2] = o[2];
        }
        else
        {
          int s0, q0, s1, q1;
          float a, b;
          if (!edge(s, q, s0, q0, s1, q1, a, b))
            continue;
          const float* t00 = tex.ptr<float>(q0) + 3 * s0;
          const float* t01 = tex.ptr<float>(q0) + 3 * s1;
          const float* t10 = tex.ptr<float>(q1) + 3 * s0;
          const float* t11 = tex.ptr<float>(q1) + 3 * s1;
          for (int k = 0; k < 3; ++k)
          {
            const float top = t00[k] + (t01[k] - t00[k]) * a, bottom = t10[k] + (t11[k] - t10[k]) * a;
            out[3 * u + k] = top + (bottom - top) * b;
          }
        }
        drawn += zb[u] == 0.f;
        zb[u] = z;
      }
      covered_[v] += drawn;
    }
  }
  const cv::Vec3f bg = scene.background;
  for (int v = 0; v < H; ++v)
  {
    if (covered_[v] == W)
      continue;  // every pixel of the row sees a plane
    const float* zb = zbuf_.ptr<float>(v);
    cv::Vec3f* out = rad_.ptr<cv::Vec3f>(v);
    for (int u = 0; u < W; ++u)
      if (zb[u] == 0.f)
        out[u] = bg;
  }
}

void WarpRenderer::renderRadiance(const Scene& scene, const CameraIntrinsics& cam, const Pose& T_world_cam)
{
  const int W = cam.width, H = cam.height;
  rad_.create(H, W, CV_32FC3);
  rad_.setTo(cv::Scalar(scene.background[0], scene.background[1], scene.background[2]));
  zbuf_.create(H, W, CV_32FC1);
  zbuf_.setTo(0.f);
  const Eigen::Matrix3d K = cam.K();
  const Pose T_cam_world = T_world_cam.inverse();
  for (const Plane& pl : scene.planes)
  {
    if (pl.texture.type() != CV_32FC3 || pl.texture.cols < 2 || pl.texture.rows < 2)
      throw std::invalid_argument("render: plane textures must be CV_32FC3, at least 2x2 texels");
    const cv::Mat* tex = &pl.texture;
    if (pl.repeat_x > 1 || pl.repeat_y > 1)
    {
      cv::repeat(pl.texture, pl.repeat_y, pl.repeat_x, tiled_);
      tex = &tiled_;
    }
    const Pose T = T_cam_world * pl.T_world_plane;
    const Eigen::Matrix3d R = T.linear();
    const Eigen::Vector3d t = T.translation();
    // texel centre (s, q) -> the plane's point (x, y) = ((s + 0.5) w / TW - w / 2, ...) -> camera
    const double ku = pl.width / tex->cols, kv = pl.height / tex->rows;
    Eigen::Matrix3d A;
    A.col(0) = R.col(0) * ku;
    A.col(1) = R.col(1) * kv;
    A.col(2) = t + R.col(0) * (0.5 * ku - 0.5 * pl.width) + R.col(1) * (0.5 * kv - 0.5 * pl.height);
    const Eigen::Matrix3d KA = K * A;
    if (std::fabs(KA.determinant()) < 1e-12 || std::fabs(R.col(2).dot(t)) < 1e-12)
      continue;  // seen edge-on
    const Eigen::Matrix3d G = KA.inverse();  // image pixel -> texel (homogeneous); its 3rd row: 1 / depth
    cv::Mat M(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        M.at<double>(r, c) = G(r, c);
    cv::warpPerspective(*tex, warped_, M, cv::Size(W, H), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                        cv::BORDER_REPLICATE);
    const double smax = tex->cols - 0.5, qmax = tex->rows - 0.5;
    for (int v = 0; v < H; ++v)
    {
      float* zb = zbuf_.ptr<float>(v);
      cv::Vec3f* out = rad_.ptr<cv::Vec3f>(v);
      const cv::Vec3f* in = warped_.ptr<cv::Vec3f>(v);
      for (int u = 0; u < W; ++u)
      {
        const double w = G(2, 0) * u + G(2, 1) * v + G(2, 2);
        if (!(w > 0.0))
          continue;  // behind the camera
        const double s = (G(0, 0) * u + G(0, 1) * v + G(0, 2)) / w, q = (G(1, 0) * u + G(1, 1) * v + G(1, 2)) / w;
        if (!(s >= -0.5 && s <= smax && q >= -0.5 && q <= qmax))
          continue;
        const float z = static_cast<float>(1.0 / w);
        if (zb[u] != 0.f && zb[u] <= z)
          continue;  // a nearer plane was drawn here
        zb[u] = z;
        out[u] = in[u];
      }
    }
  }
}

std::unique_ptr<Renderer> makeRenderer(const std::string& name)
{
  if (name == "raster")
    return std::make_unique<Renderer>();
  if (name == "warp")
    return std::make_unique<WarpRenderer>();
  throw std::invalid_argument("renderer '" + name + "': valid are raster (hbvs's own) and warp (OpenCV's warpPerspective)");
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
void DepthEffects::validate() const
{
  if (!(noise >= 0.0 && noise <= 1.0))
    throw std::invalid_argument("depth noise = " + std::to_string(noise) + ": valid [0, 1] (sigma = noise Z^2 [m])");
  if (!(holes >= 0.0 && holes <= 1.0))
    throw std::invalid_argument("depth holes = " + std::to_string(holes) + ": valid [0, 1] (a fraction of 8x8 blocks)");
}

void depthReading(const cv::Mat& depth, const DepthEffects& fx, std::mt19937& rng, cv::Mat& out)
{
  if (depth.type() != CV_32FC1)
    throw std::invalid_argument("depthReading: the depth must be CV_32FC1 [m]");
  fx.validate();
  out.create(depth.size(), CV_32FC1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  std::bernoulli_distribution hole(fx.holes);
  constexpr int kBlock = 8;
  for (int by = 0; by < depth.rows; by += kBlock)
    for (int bx = 0; bx < depth.cols; bx += kBlock)
    {
      const bool missing = fx.holes > 0.0 && hole(rng);
      for (int y = by; y < std::min(by + kBlock, depth.rows); ++y)
      {
        const float* z = depth.ptr<float>(y);
        float* o = out.ptr<float>(y);
        for (int x = bx; x < std::min(bx + kBlock, depth.cols); ++x)
        {
          const float noise = fx.noise > 0.0 ? static_cast<float>(fx.noise) * z[x] * z[x] * gauss(rng) : 0.0f;
          o[x] = missing || !(z[x] > 0.0f) ? nan : std::max(z[x] + noise, 1e-3f);
        }
      }
    }
}
}  // namespace hbvs
