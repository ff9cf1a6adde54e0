// Key-frame sets of recorded visual paths (keyframes.yaml, written by scripts/hbvs_keyframes.py). No ROS.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace hbvs
{
struct KeyframeSet
{
  std::vector<cv::Mat> images;  ///< CV_8UC3 (BGR) or CV_8UC1, all of one size
  std::vector<double> stamps;   ///< [s], increasing; empty unless requested
};

/// Reads a key-frame index
///   keyframes:
///     - {file: kf_000.png, stamp: 0.0}   # file relative to the index's folder, stamp [s]
/// loading the images as BGR when `colour`, else gray, and the stamps when `need_stamps`.
/// Throws std::invalid_argument naming the file and the problem (unreadable, empty list, a
/// missing file or stamp, images of different sizes, stamps that do not increase).
KeyframeSet loadKeyframeSet(const std::string& index, bool colour, bool need_stamps);
}  // namespace hbvs
