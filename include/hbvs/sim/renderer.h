// Renders a Scene through the plane-induced homographies of its planes, with image effects.
// Hand-written (see renderer.cpp for why not cv::warpPerspective). No ROS.
#pragma once

#include "hbvs/sim/scene.h"

#include <memory>
#include <random>
#include <string>
#include <vector>

namespace hbvs
{
/// Image effects, applied in order: illumination scale, occluder, Gaussian noise.
struct ImageEffects
{
  double illumination = 1.0;  ///< global gain on the rendered radiance (1: unchanged), >= 0
  double noise_sigma = 0.0;   ///< additive Gaussian noise [gray levels]
  bool occluder = false;      ///< draw a textured rectangle moving across the view
  cv::Mat occluder_texture;   ///< CV_32FC3; a flat gray box if empty
  cv::Rect2d occluder_rect{0, 0, 0.2, 0.6};  ///< at t = 0, in fractions of the image size
  double occluder_speed = 0.1;               ///< horizontal speed [image widths / s]
};

/// What a depth camera makes of the true depth (hbvs_sim's depth/image_raw).
struct DepthEffects
{
  double noise = 0.0;  ///< Gaussian noise of sigma `noise` Z^2 [m] at depth Z [m] (stereo and structured light grow as Z^2), >= 0
  double holes = 0.0;  ///< the fraction of 8x8-pixel blocks without a reading (dark, specular or occluded patches), [0, 1]
  /// Throws std::invalid_argument naming a value out of its range.
  void validate() const;
};

/// The depth camera's reading of the true depth `depth` [m] (CV_32FC1, 0 where no plane is seen):
/// NaN where there is no reading (no plane, a hole: REP 118), the noise of `fx` elsewhere. `out` is
/// CV_32FC1 of the same size (no allocation once warm); `rng` drives noise and holes.
void depthReading(const cv::Mat& depth, const DepthEffects& fx, std::mt19937& rng, cv::Mat& out);

/// Renders scenes into images; keeps its buffers between calls (no allocation once warm).
class Renderer
{
public:
  virtual ~Renderer() = default;
  /// Renders the scene seen by a camera at T_world_cam (optical frame). `type`: CV_8UC1,
  /// CV_8UC3, CV_32FC1 or CV_32FC3 (0..255, BGR). The nearest plane wins at every pixel; pixels
  /// that see no plane get the background. Bilinear texture sampling.
  void render(const Scene& scene, const CameraIntrinsics& cam, const Pose& T_world_cam, int type, cv::Mat& out);
  /// As render, with effects at time t [s]; `rng` drives the noise (seed it for determinism).
  void render(const Scene& scene, const CameraIntrinsics& cam, const Pose& T_world_cam, int type, cv::Mat& out,
              const ImageEffects& fx, double t, std::mt19937& rng);
  /// The depth of the last render [m] per pixel (0 where no plane), CV_32FC1.
  const cv::Mat& depth() const { return zbuf_; }

protected:
  /// Fills rad_ (the scene's radiance, BGR) and zbuf_ (depth, 0 where no plane) for the camera.
  virtual void renderRadiance(const Scene& scene, const CameraIntrinsics& cam, const Pose& T_world_cam);
  void convert(int type, cv::Mat& out) const;
  std::vector<float> srow_, qrow_, zrow_;  // one row's texel positions and depths
  std::vector<int> covered_;               // per row: pixels that see a plane
  cv::Mat rad_;   // CV_32FC3
  cv::Mat zbuf_;  // CV_32FC1, depth
};

/// A second, independent image path for measuring what was not tuned on: each plane's texture
/// warped into the image by OpenCV (cv::warpPerspective of the plane-induced homography, its
/// bilinear interpolation at 1/32 px and its own borders), the nearest plane winning per pixel.
/// Allocates (a test renderer). Tiled planes are tiled with cv::repeat first.
class WarpRenderer : public Renderer
{
protected:
  void renderRadiance(const Scene& scene, const CameraIntrinsics& cam, const Pose& T_world_cam) override;

private:
  cv::Mat warped_, tiled_;
};

/// "raster" (Renderer) or "warp" (WarpRenderer); throws std::invalid_argument naming the valid ones.
std::unique_ptr<Renderer> makeRenderer(const std::string& name);

/// Projects a world point [m] into the image [px]; false if behind the camera.
bool projectPoint(const CameraIntrinsics& cam, const Pose& T_world_cam, const Eigen::Vector3d& p_world,
                  Eigen::Vector2d& uv);

}  // namespace hbvs
