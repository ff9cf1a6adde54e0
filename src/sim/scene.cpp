// Scenes: textured planes loaded from YAML, textures prepared for rendering.
#include "hbvs/sim/scene.h"
#include "hbvs/se3.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <stdexcept>

namespace hbvs
{
Plane makePlane(const std::string& image_path, double width, double height, const Pose& T_world_plane,
                double pixels_per_metre, double texture_blur)
{
  cv::Mat img = cv::imread(image_path, cv::IMREAD_COLOR);
  if (img.empty())
    throw std::invalid_argument("cannot read texture image '" + image_path + "'");
  if (!(width > 0.0) || !(height >= 0.0))
    throw std::invalid_argument("plane size " + std::to_string(width) + " x " + std::to_string(height) +
                                " m: width must be > 0, height >= 0 (0: from the aspect ratio)");
  Plane p;
  p.width = width;
  p.height = height > 0.0 ? height : width * img.rows / img.cols;
  if (pixels_per_metre > 0.0)
  {
    const int tw = std::max(2, static_cast<int>(std::lround(p.width * pixels_per_metre)));
    const int th = std::max(2, static_cast<int>(std::lround(p.height * pixels_per_metre)));
    cv::Mat r;
    cv::resize(img, r, cv::Size(tw, th), 0, 0, tw < img.cols ? cv::INTER_AREA : cv::INTER_LINEAR);
    img = r;
  }
  img.convertTo(p.texture, CV_32FC3);
  if (texture_blur > 0.0)
    cv::GaussianBlur(p.texture, p.texture, cv::Size(), texture_blur, texture_blur, cv::BORDER_REPLICATE);
  p.T_world_plane = T_world_plane;
  return p;
}

Scene loadScene(const std::string& yaml_path, const std::string& data_dir)
{
  YAML::Node root;
  try
  {
    root = YAML::LoadFile(yaml_path);
  }
  catch (const std::exception& e)
  {
    throw std::invalid_argument("cannot load scene '" + yaml_path + "': " + e.what());
  }
  Scene s;
  try
  {
    if (root["background"])
    {
      const auto b = root["background"].as<std::vector<double>>();
      if (b.size() != 3)
        throw std::invalid_argument("background needs 3 values [b, g, r]");
      s.background = cv::Vec3f(b[0], b[1], b[2]);
    }
    const double ppm = root["pixels_per_metre"] ? root["pixels_per_metre"].as<double>() : 0.0;
    const double blur = root["texture_blur"] ? root["texture_blur"].as<double>() : 0.0;
    if (!root["planes"] || !root["planes"].IsSequence() || root["planes"].size() == 0)
      throw std::invalid_argument("no 'planes' list");
    for (const auto& n : root["planes"])
    {
      const std::string tex = n["texture"].as<std::string>();
      const double w = n["width"].as<double>();
      const double h = n["height"] ? n["height"].as<double>() : 0.0;
      std::vector<double> pos{0, 0, 0}, rpy{0, 0, 0};
      if (n["position"])
        pos = n["position"].as<std::vector<double>>();
      if (n["rpy_deg"])
        rpy = n["rpy_deg"].as<std::vector<double>>();
      if (pos.size() != 3 || rpy.size() != 3)
        throw std::invalid_argument("position and rpy_deg need 3 values");
      const double d = M_PI / 180.0;
      const double plane_ppm = n["pixels_per_metre"] ? n["pixels_per_metre"].as<double>() : ppm;
      const double plane_blur = n["texture_blur"] ? n["texture_blur"].as<double>() : blur;
      const std::string path = (!tex.empty() && tex[0] == '/') ? tex : data_dir + "/" + tex;
      std::vector<int> rep{1, 1};
      if (n["repeat"])
        rep = n["repeat"].as<std::vector<int>>();
      if (rep.size() != 2 || rep[0] < 1 || rep[1] < 1)
        throw std::invalid_argument("repeat needs 2 integers >= 1");
      // The texture is resampled for one tile: width / nx by height / ny.
      Plane pl = makePlane(path, w / rep[0], h / rep[1],
                           poseFromXyzRpy(pos[0], pos[1], pos[2], rpy[0] * d, rpy[1] * d, rpy[2] * d), plane_ppm, plane_blur);
      pl.width *= rep[0];
      pl.height = (h > 0.0 ? h / rep[1] : pl.height) * rep[1];
      pl.repeat_x = rep[0];
      pl.repeat_y = rep[1];
      s.planes.push_back(pl);
    }
  }
  catch (const YAML::Exception& e)
  {
    throw std::invalid_argument("scene '" + yaml_path + "': " + e.what());
  }
  catch (const std::invalid_argument& e)
  {
    throw std::invalid_argument("scene '" + yaml_path + "': " + e.what());
  }
  return s;
}
}  // namespace hbvs
