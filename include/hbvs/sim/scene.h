// Scenes of the planar-scene simulator: textured rectangles in the world. No ROS.
#pragma once

#include "hbvs/types.h"

#include <opencv2/core.hpp>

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

}  // namespace hbvs
