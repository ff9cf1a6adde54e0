#include "hbvs/keyframes.h"
#include "hbvs/path_follower.h"

#include <opencv2/imgcodecs.hpp>
#include <yaml-cpp/yaml.h>

#include <stdexcept>

namespace hbvs
{
KeyframeSet loadKeyframeSet(const std::string& index, bool colour, bool need_stamps)
{
  YAML::Node root;
  try
  {
    root = YAML::LoadFile(index);
  }
  catch (const std::exception& e)
  {
    throw std::invalid_argument("cannot read '" + index + "': " + e.what());
  }
  const YAML::Node list = root["keyframes"];
  if (!list || !list.IsSequence() || list.size() == 0)
    throw std::invalid_argument("'" + index + "' has no 'keyframes' list, or it is empty");
  const std::string dir = index.find('/') == std::string::npos ? "." : index.substr(0, index.rfind('/'));
  KeyframeSet set;
  for (const auto& k : list)
  {
    const std::string which = "'" + index + "': key-frame " + std::to_string(set.images.size());
    if (!k["file"])
      throw std::invalid_argument(which + " has no 'file'");
    const std::string f = k["file"].as<std::string>();
    const std::string path = (!f.empty() && f[0] == '/') ? f : dir + "/" + f;
    cv::Mat img = cv::imread(path, colour ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE);
    if (img.empty())
      throw std::invalid_argument("cannot read key-frame image '" + path + "'");
    if (!set.images.empty() && img.size() != set.images.front().size())
      throw std::invalid_argument("key-frame '" + path + "' has another size than the first one");
    if (need_stamps)
    {
      try
      {
        set.stamps.push_back(k["stamp"].as<double>());
      }
      catch (const std::exception&)
      {
        throw std::invalid_argument(which + " has no numeric 'stamp' (needed by ~keyframe_feedforward)");
      }
    }
    set.images.push_back(img);
  }
  try
  {
    checkKeyframeStamps(set.stamps);
  }
  catch (const std::invalid_argument& e)
  {
    throw std::invalid_argument("'" + index + "': " + e.what());
  }
  return set;
}
}  // namespace hbvs
