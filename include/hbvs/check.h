// The one parameter check of hbvs: every validate() of the core and every parameter read of the
// nodes names the bad value and its valid range through these helpers.
#pragma once

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace hbvs
{
/// Throws std::invalid_argument(message) unless ok.
inline void require(bool ok, const std::string& message)
{
  if (!ok)
    throw std::invalid_argument(message);
}

/// Formats a number as a user reads it (shortest of %g, no trailing zeros).
inline std::string showNumber(double v)
{
  std::ostringstream s;
  s << v;
  return s.str();
}

/// The message of a range failure: "name = v unit: valid range [lo, hi]" (`open`: "(lo, hi]").
inline std::string rangeMessage(const char* name, double v, double lo, double hi, const char* unit, bool open)
{
  return std::string(name) + " = " + showNumber(v) + (*unit ? std::string(" ") + unit : std::string()) +
         ": valid range " + (open ? "(" : "[") + showNumber(lo) + ", " + showNumber(hi) + "]";
}

/// Throws std::invalid_argument "`name` = v unit: valid range [lo, hi]" unless v is finite and
/// lo <= v <= hi. `unit` (e.g. "m", "px") is printed after the value when not empty. Builds no
/// string unless it throws (validate() runs inside the control loop).
inline void requireRange(const char* name, double v, double lo, double hi, const char* unit = "")
{
  if (!(std::isfinite(v) && v >= lo && v <= hi))
    throw std::invalid_argument(rangeMessage(name, v, lo, hi, unit, false));
}

/// As requireRange for an open lower bound: lo < v <= hi.
inline void requireAbove(const char* name, double v, double lo, double hi, const char* unit = "")
{
  if (!(std::isfinite(v) && v > lo && v <= hi))
    throw std::invalid_argument(rangeMessage(name, v, lo, hi, unit, true));
}
}  // namespace hbvs
