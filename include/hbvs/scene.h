// Planar-scene simulator of the core: textured planes rendered through plane-induced
// homographies, image effects, and camera kinematics. No ROS.
#pragma once

#include "hbvs/types.h"

#include <opencv2/core.hpp>

#include <random>
#include <string>
#include <vector>

namespace hbvs
{
/// A textured rectangle. Its frame: origin at the centre, x along the texture's columns, y along
/// its rows, z the normal; the texture spans [-width/2, width/2] x [-height/2, height/2].
struct Plane
{
  cv::Mat texture;                 ///< CV_32FC3, BGR, 0..255
  double width = 1.0;              ///< [m]
  double height = 1.0;             ///< [m]
  Pose T_world_plane = Pose::Identity();
  int repeat_x = 1;                ///< the texture tiles this many times along the width
  int repeat_y = 1;                ///< ... and along the height
};

struct Scene
{
  std::vector<Plane> planes;
  cv::Vec3f background{0.f, 0.f, 0.f};  ///< BGR value of pixels that see no plane
};

/// Builds a plane from an image file (colour or gray). The texture is resampled (area
/// averaging) to `pixels_per_metre` when > 0, so that it is not minified much at the working
/// distance (bilinear sampling of a minified texture aliases). Height 0: from the aspect ratio.
/// Throws std::invalid_argument if the file cannot be read or sizes are bad.
/// `texture_blur` [texels] > 0 smooths the texture after resampling: bilinear sampling has
/// derivative kinks at texel boundaries, which second-derivative features (HOG) see as noise.
Plane makePlane(const std::string& image_path, double width, double height, const Pose& T_world_plane,
                double pixels_per_metre = 0.0, double texture_blur = 0.0);

/// Loads a scene from YAML:
///   background: [b, g, r]
///   pixels_per_metre: 1000          # optional default for the planes
///   texture_blur: 1.0               # optional default for the planes [texels]
///   planes:
///     - texture: textures/coffee.png # relative to data_dir
///       width: 0.6                   # [m]
///       height: 0.4                  # [m], optional
///       position: [x, y, z]          # plane centre in the world frame [m]
///       rpy_deg: [rx, ry, rz]        # R = Rx Ry Rz [deg]
///       repeat: [nx, ny]             # optional texture tiling (width and height hold nx x ny copies)
/// Throws std::invalid_argument naming the file and the bad entry.
Scene loadScene(const std::string& yaml_path, const std::string& data_dir);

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

/// Renders scenes into images; keeps its buffers between calls (no allocation once warm).
class Renderer
{
public:
  /// Renders the scene seen by a camera at T_world_cam (optical frame). `type`: CV_8UC1,
  /// CV_8UC3, CV_32FC1 or CV_32FC3 (0..255, BGR). The nearest plane wins at every pixel; pixels
  /// that see no plane get the background. Bilinear texture sampling.
  void render(const Scene& scene, const CameraIntrinsics& cam, const Pose& T_world_cam, int type, cv::Mat& out);
  /// As render, with effects at time t [s]; `rng` drives the noise (seed it for determinism).
  void render(const Scene& scene, const CameraIntrinsics& cam, const Pose& T_world_cam, int type, cv::Mat& out,
              const ImageEffects& fx, double t, std::mt19937& rng);
  /// The depth of the last render [m] per pixel (0 where no plane), CV_32FC1.
  const cv::Mat& depth() const { return zbuf_; }

private:
  void renderRadiance(const Scene& scene, const CameraIntrinsics& cam, const Pose& T_world_cam);
  void convert(int type, cv::Mat& out) const;
  cv::Mat rad_;   // CV_32FC3
  cv::Mat zbuf_;  // CV_32FC1, depth
};

/// Projects a world point [m] into the image [px]; false if behind the camera.
bool projectPoint(const CameraIntrinsics& cam, const Pose& T_world_cam, const Eigen::Vector3d& p_world,
                  Eigen::Vector2d& uv);

/// A free-flying camera (6-DoF gantry end effector): the commanded camera twist (optical
/// frame, m/s and rad/s) is integrated with the exact SE(3) exponential.
class GantryCamera
{
public:
  explicit GantryCamera(const Pose& T_world_cam = Pose::Identity()) : pose_(T_world_cam) {}
  /// Applies `twist` for dt [s] (> 0), after saturation to the limits (0 = none).
  void step(const Twist& twist, double dt);
  const Pose& pose() const { return pose_; }
  void setPose(const Pose& T_world_cam) { pose_ = T_world_cam; }
  double max_linear = 0.0;   ///< [m/s]
  double max_angular = 0.0;  ///< [rad/s]

private:
  Pose pose_;
};

/// A unicycle robot (Pioneer) on the world's ground plane z = 0, base_link x forward, z up, with a
/// camera fixed by T_base_cam (optical frame).
class UnicycleRobot
{
public:
  UnicycleRobot(double x, double y, double yaw, const Pose& T_base_cam) : x_(x), y_(y), yaw_(yaw), T_base_cam_(T_base_cam) {}
  /// Exact arc integration of forward speed v [m/s] and yaw rate w [rad/s] over dt [s].
  void step(double v, double w, double dt);
  Pose basePose() const;    ///< T_world_base
  Pose cameraPose() const;  ///< T_world_cam = T_world_base T_base_cam
  const Pose& baseToCamera() const { return T_base_cam_; }
  void set(double x, double y, double yaw)
  {
    x_ = x;
    y_ = y;
    yaw_ = yaw;
  }
  double x() const { return x_; }
  double y() const { return y_; }
  double yaw() const { return yaw_; }
  double max_linear = 0.0;   ///< [m/s], 0 = none
  double max_angular = 0.0;  ///< [rad/s], 0 = none

private:
  double x_, y_, yaw_;
  Pose T_base_cam_;
};

/// The usual forward-looking camera mount: optical z along base x, optical x along -base y,
/// optical y along -base z, at `height` [m] above the base origin and `forward` [m] ahead.
Pose forwardCameraMount(double forward, double height);
}  // namespace hbvs
