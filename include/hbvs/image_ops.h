// Allocation-free image operations of the core (float planes, gray levels 0..255).
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace hbvs
{
/// Converts CV_8UC1/CV_8UC3(BGR)/CV_32FC1/CV_32FC3 to a CV_32FC1 gray plane in [0, 255]
/// (BGR weights 0.114, 0.587, 0.299). Throws std::invalid_argument on other types or empty input.
void toGrayFloat(const cv::Mat& in, cv::Mat& out);
/// Converts CV_8UC3/CV_32FC3 (BGR, 0..255) to CV_32FC3. Throws std::invalid_argument otherwise.
void toBgrFloat(const cv::Mat& in, cv::Mat& out);

/// The mean of n frames, one call per frame: adds `frame`, the k-th (0-based), to `sum` (CV_32F,
/// restarted at k == 0); at k == n - 1 writes their mean, rounded to the frame's type, into `mean`
/// (a desired image taken from a camera: its noise / sqrt(n)). Throws std::invalid_argument for
/// frames that differ in size or type, or k outside [0, n).
void meanOfFrames(const cv::Mat& frame, int k, cv::Mat& sum, cv::Mat& mean, int n);

/// Separable Gaussian blur of a CV_32FC1 or CV_32FC3 image with standard deviation sigma [px]
/// (kernel radius ceil(3 sigma)), border replicated; sigma == 0 copies. `tmp` and `kernel` are
/// scratch buffers kept by the caller, so that a warm call does not allocate.
void gaussianBlur(const cv::Mat& in, cv::Mat& out, double sigma, cv::Mat& tmp, std::vector<float>& kernel);
/// Kernel radius used by gaussianBlur for sigma [px].
int blurRadius(double sigma);

/// Central differences of a CV_32FC1 plane: du = (I(u+1) - I(u-1)) / 2, dv likewise [units/px].
/// The outermost row/column is set to 0 (the feature grids never use it).
void centralDiff(const cv::Mat& in, cv::Mat& du, cv::Mat& dv);
/// As centralDiff, for an angle plane in degrees with period `period`: differences are wrapped
/// into (-period/2, period/2] so that the 0/360 seam of hue gives no spurious gradient.
void centralDiffCyclic(const cv::Mat& in, cv::Mat& du, cv::Mat& dv, float period);

/// BGR float (0..255) to hue [deg, 0..360), saturation [0..1], value [0..255] planes
/// (the standard hexcone HSV). Hue is set to 0 where the pixel is gray (max == min).
void bgrToHsv(const cv::Mat& bgr, cv::Mat& hue, cv::Mat& sat, cv::Mat& val);
}  // namespace hbvs

namespace hbvs
{
/// One level of a Gaussian pyramid of a CV_32FC1 or CV_32FC3 image: the 5-tap binomial filter
/// [1 4 6 4 1] / 16 (sigma 1 px at the input's resolution), border replicated, then every other
/// row and column: out is ((cols + 1) / 2) x ((rows + 1) / 2) and its pixel (u, v) is the input's
/// (2u, 2v), so the intrinsics halve (fx/2, cx/2). Hand-written (cv::pyrDown allocates its row
/// buffers on every call); `tmp` is the caller's scratch buffer, so a warm call does not allocate.
void pyrDownFloat(const cv::Mat& in, cv::Mat& out, cv::Mat& tmp);
/// pyrDownFloat of a CV_8UC1 / CV_8UC3 image converted to float, without the conversion: the same
/// result to the last bit (the sums are exact in 16-bit integers and the scalings are powers of 2),
/// into a CV_32FC1 / CV_32FC3 `out`; `tmp` (CV_16U) is the caller's scratch buffer.
void pyrDown8u(const cv::Mat& in, cv::Mat& out, cv::Mat& tmp);

/// The inverse depth [1/m] of a depth image [m] (CV_32FC1; 0, NaN and inf are no reading) at a
/// pyramid level of size `size`: per pixel (u, v) of the level, the inverse of the mean of the valid
/// readings of the image's row s v, columns [s u - s/2, s u + s/2) (s = 2^level). A pixel without a
/// reading is filled along its row, linearly in 1/Z between its nearest readings (exact on a plane), a
/// row without any from the nearest row above (below, before the first); `fallback` [1/m] everywhere if
/// the image has no reading. `inverse` is CV_32FC1 of `size` (allocation-free). Returns how many of the
/// level's pixels had no reading.
int inverseDepthAtLevel(const cv::Mat& depth, int level, cv::Size size, double fallback, cv::Mat& inverse);
/// Variance [full-resolution px^2] of the blur that `level` pyrDownFloat steps apply: (4^level - 1) / 3.
double pyramidVariance(int level);
}  // namespace hbvs
