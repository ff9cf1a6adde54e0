#include "hbvs/image_ops.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "hbvs/wide_loops.h"

#include <opencv2/core/hal/intrin.hpp>

namespace hbvs
{
namespace
{
std::string describe(const cv::Mat& m)
{
  return std::to_string(m.cols) + "x" + std::to_string(m.rows) + " with " + std::to_string(m.channels()) +
         " channel(s) of depth " + std::to_string(m.depth());
}
}  // namespace

void meanOfFrames(const cv::Mat& frame, int k, cv::Mat& sum, cv::Mat& mean, int n)
{
  if (frame.empty() || n < 1 || k < 0 || k >= n)
    throw std::invalid_argument("meanOfFrames: an empty frame, or frame " + std::to_string(k) + " of " +
                                std::to_string(n));
  if (k == 0)
    frame.convertTo(sum, CV_MAKETYPE(CV_32F, frame.channels()));
  else if (sum.size() != frame.size() || sum.channels() != frame.channels())
    throw std::invalid_argument("meanOfFrames: frames differ in size or type");
  else
    cv::add(sum, frame, sum, cv::noArray(), sum.type());
  if (k == n - 1)
    sum.convertTo(mean, frame.type(), 1.0 / n);
}

void toGrayFloat(const cv::Mat& in, cv::Mat& out)
{
  if (in.empty())
    throw std::invalid_argument("image is empty");
  out.create(in.rows, in.cols, CV_32FC1);
  const int t = in.type();
  for (int r = 0; r < in.rows; ++r)
  {
    float* o = out.ptr<float>(r);
    if (t == CV_8UC1)
    {
      const uchar* p = in.ptr<uchar>(r);
      for (int c = 0; c < in.cols; ++c)
        o[c] = p[c];
    }
    else if (t == CV_32FC1)
    {
      const float* p = in.ptr<float>(r);
      for (int c = 0; c < in.cols; ++c)
        o[c] = p[c];
    }
    else if (t == CV_8UC3)
    {
      const uchar* p = in.ptr<uchar>(r);
      for (int c = 0; c < in.cols; ++c)
        o[c] = 0.114f * p[3 * c] + 0.587f * p[3 * c + 1] + 0.299f * p[3 * c + 2];
    }
    else if (t == CV_32FC3)
    {
      const float* p = in.ptr<float>(r);
      for (int c = 0; c < in.cols; ++c)
        o[c] = 0.114f * p[3 * c] + 0.587f * p[3 * c + 1] + 0.299f * p[3 * c + 2];
    }
    else
    {
      throw std::invalid_argument("unsupported image type (" + describe(in) +
                                  "): expected 8-bit or float, 1 (gray) or 3 (BGR) channels");
    }
  }
}

void toBgrFloat(const cv::Mat& in, cv::Mat& out)
{
  if (in.empty())
    throw std::invalid_argument("image is empty");
  if (in.type() == CV_8UC3)
    in.convertTo(out, CV_32FC3);
  else if (in.type() == CV_32FC3)
    in.copyTo(out);
  else
    throw std::invalid_argument("colour feature needs a 3-channel BGR image, got " + describe(in));
}

int blurRadius(double sigma)
{
  return sigma > 0.0 ? static_cast<int>(std::ceil(3.0 * sigma)) : 0;
}

HBVS_WIDE_LOOPS void gaussianBlur(const cv::Mat& in, cv::Mat& out, double sigma, cv::Mat& tmp,
                                  std::vector<float>& kernel)
{
  if (sigma <= 0.0)
  {
    in.copyTo(out);
    return;
  }
  const int rad = blurRadius(sigma);
  const int ch = in.channels();
  const int W = in.cols, H = in.rows, n = W * ch;
  // kernel[0..rad] holds the normalised half kernel; the rest is a padded-row scratch buffer.
  kernel.resize(rad + 1 + n + 2 * rad * ch);
  double sum = 0.0;
  for (int k = -rad; k <= rad; ++k)
    sum += std::exp(-0.5 * k * k / (sigma * sigma));
  for (int k = 0; k <= rad; ++k)
    kernel[k] = static_cast<float>(std::exp(-0.5 * k * k / (sigma * sigma)) / sum);
  const float* kk = kernel.data();
  float* pad = kernel.data() + rad + 1;
  tmp.create(H, W, in.type());
  out.create(H, W, in.type());
  // Horizontal pass: the row, replicated at both ends, then a symmetric sum of shifted copies;
  // every inner loop runs over contiguous floats, which the compiler vectorises.
  for (int r = 0; r < H; ++r)
  {
    const float* p = in.ptr<float>(r);
    for (int j = 0; j < rad; ++j)
      for (int k = 0; k < ch; ++k)
      {
        pad[j * ch + k] = p[k];
        pad[(rad + W + j) * ch + k] = p[(W - 1) * ch + k];
      }
    std::copy(p, p + n, pad + rad * ch);
    float* __restrict o = tmp.ptr<float>(r);
    const float* __restrict c = pad + rad * ch;
    const float k0 = kk[0];
    for (int i = 0; i < n; ++i)
      o[i] = k0 * c[i];
    for (int j = 1; j <= rad; ++j)
    {
      const float kj = kk[j];
      const float* __restrict a = c - j * ch;
      const float* __restrict b = c + j * ch;
      for (int i = 0; i < n; ++i)
        o[i] += kj * (a[i] + b[i]);
    }
  }
  // Vertical pass, row by row, symmetric likewise.
  for (int r = 0; r < H; ++r)
  {
    float* __restrict o = out.ptr<float>(r);
    const float* __restrict c = tmp.ptr<float>(r);
    const float k0 = kk[0];
    for (int i = 0; i < n; ++i)
      o[i] = k0 * c[i];
    for (int j = 1; j <= rad; ++j)
    {
      const float* __restrict a = tmp.ptr<float>(std::max(r - j, 0));
      const float* __restrict b = tmp.ptr<float>(std::min(r + j, H - 1));
      const float kj = kk[j];
      for (int i = 0; i < n; ++i)
        o[i] += kj * (a[i] + b[i]);
    }
  }
}

namespace
{
template <class Wrap>
void diffImpl(const cv::Mat& in, cv::Mat& du, cv::Mat& dv, Wrap wrap)
{
  CV_Assert(in.type() == CV_32FC1);
  const int W = in.cols, H = in.rows;
  du.create(H, W, CV_32FC1);
  dv.create(H, W, CV_32FC1);
  for (int r = 0; r < H; ++r)
  {
    float* pu = du.ptr<float>(r);
    float* pv = dv.ptr<float>(r);
    if (r == 0 || r == H - 1)
    {
      for (int c = 0; c < W; ++c)
        pu[c] = pv[c] = 0.f;
      continue;
    }
    const float* p = in.ptr<float>(r);
    const float* up = in.ptr<float>(r - 1);
    const float* dn = in.ptr<float>(r + 1);
    pu[0] = pv[0] = pu[W - 1] = pv[W - 1] = 0.f;
    for (int c = 1; c < W - 1; ++c)
    {
      pu[c] = 0.5f * wrap(p[c + 1] - p[c - 1]);
      pv[c] = 0.5f * wrap(dn[c] - up[c]);
    }
  }
}
}  // namespace

void centralDiff(const cv::Mat& in, cv::Mat& du, cv::Mat& dv)
{
  diffImpl(in, du, dv, [](float d) { return d; });
}

void centralDiffCyclic(const cv::Mat& in, cv::Mat& du, cv::Mat& dv, float period)
{
  const float half = 0.5f * period;
  diffImpl(in, du, dv, [period, half](float d) {
    if (d > half)
      d -= period;
    else if (d <= -half)
      d += period;
    return d;
  });
}

void bgrToHsv(const cv::Mat& bgr, cv::Mat& hue, cv::Mat& sat, cv::Mat& val)
{
  CV_Assert(bgr.type() == CV_32FC3);
  hue.create(bgr.rows, bgr.cols, CV_32FC1);
  sat.create(bgr.rows, bgr.cols, CV_32FC1);
  val.create(bgr.rows, bgr.cols, CV_32FC1);
  for (int r = 0; r < bgr.rows; ++r)
  {
    const float* p = bgr.ptr<float>(r);
    float* h = hue.ptr<float>(r);
    float* s = sat.ptr<float>(r);
    float* v = val.ptr<float>(r);
    for (int c = 0; c < bgr.cols; ++c)
    {
      const float b = p[3 * c], g = p[3 * c + 1], rr = p[3 * c + 2];
      const float mx = std::max(rr, std::max(g, b));
      const float mn = std::min(rr, std::min(g, b));
      const float d = mx - mn;
      v[c] = mx;
      s[c] = mx > 0.f ? d / mx : 0.f;
      float hh = 0.f;
      if (d > 0.f)
      {
        if (mx == rr)
          hh = 60.f * (g - b) / d;
        else if (mx == g)
          hh = 120.f + 60.f * (b - rr) / d;
        else
          hh = 240.f + 60.f * (rr - g) / d;
        if (hh < 0.f)
          hh += 360.f;
        if (hh >= 360.f)
          hh -= 360.f;
      }
      h[c] = hh;
    }
  }
}
}  // namespace hbvs

namespace hbvs
{
namespace
{
// One level of the 5-tap binomial pyramid: the vertical pass first, at the kept rows only and
// over whole contiguous rows, into `tmp` of type Acc; then, row by row, the horizontal pass at every
// column (contiguous, so vectorised; the stride-2 form is not) into tmp's last row, and every other
// column of it to the float output. Replicated borders. Each pass sums a + e + 4 (b + d) + 6 c;
// float sums are scaled by 1/16 per pass, integer ones (exact) only at the end, by `scale`.
template <class In, class Acc>
HBVS_WIDE_LOOPS void pyrDownImpl(const cv::Mat& in, cv::Mat& out, cv::Mat& tmp, int acc_type, float scale)
{
  constexpr bool kInt = std::is_integral_v<Acc>;
  const int ch = in.channels(), W = in.cols, H = in.rows, w = (W + 1) / 2, h = (H + 1) / 2;
  // rows 0 .. h-1: the vertical pass; row h: a row filtered horizontally; row h+1: its kept columns.
  // Two spare values after row h for the 4-value moves of the last pixel (the row is 2 w ch >= w ch + 2).
  tmp.create(h + 3, W, CV_MAKETYPE(acc_type, ch));
  const int n = W * ch;
  for (int v = 0; v < h; ++v)
  {
    const int r = 2 * v;
    const In* __restrict a = in.ptr<In>(std::max(r - 2, 0));
    const In* __restrict b = in.ptr<In>(std::max(r - 1, 0));
    const In* __restrict c = in.ptr<In>(r);
    const In* __restrict d = in.ptr<In>(std::min(r + 1, H - 1));
    const In* __restrict e = in.ptr<In>(std::min(r + 2, H - 1));
    Acc* __restrict o = tmp.ptr<Acc>(v);
    for (int i = 0; i < n; ++i)
    {
      if constexpr (kInt)
        o[i] = static_cast<Acc>(a[i] + e[i] + 4 * (b[i] + d[i]) + 6 * c[i]);
      else
        o[i] = (a[i] + e[i] + 4.f * (b[i] + d[i]) + 6.f * c[i]) * (1.f / 16.f);
    }
  }
  out.create(h, w, CV_MAKETYPE(CV_32F, ch));
  Acc* __restrict full = tmp.ptr<Acc>(h);
  Acc* __restrict dec = tmp.ptr<Acc>(h + 1);
  const float hs = kInt ? scale : 1.f / 16.f;
  for (int v = 0; v < h; ++v)
  {
    const Acc* __restrict p = tmp.ptr<Acc>(v);
    // columns within 2 of a border, clamped
    auto clamped = [&](int col) {
      const int c0 = std::max(col - 2, 0), c1 = std::max(col - 1, 0), c3 = std::min(col + 1, W - 1),
                c4 = std::min(col + 2, W - 1);
      for (int k = 0; k < ch; ++k)
        full[ch * col + k] = static_cast<Acc>(p[ch * c0 + k] + p[ch * c4 + k] + 4 * (p[ch * c1 + k] + p[ch * c3 + k]) +
                                              6 * p[ch * col + k]);
    };
    for (int col = 0; col < std::min(2, W); ++col)
      clamped(col);
    const int i1 = (W - 2) * ch;  // interior: columns 2 .. W - 3
    for (int i = 2 * ch; i < i1; ++i)
      full[i] = static_cast<Acc>(p[i - 2 * ch] + p[i + 2 * ch] + 4 * (p[i - ch] + p[i + ch]) + 6 * p[i]);
    for (int col = std::max(2, W - 2); col < W; ++col)
      clamped(col);
    // every other column into `dec` (a plain copy; 3 channels as one 4-value move whose fourth
    // value the next pixel overwrites), then one contiguous, vectorised conversion to float
    if (ch == 1)
      for (int u = 0; u < w; ++u)
        dec[u] = full[2 * u];
    else
      for (int u = 0; u < w; ++u)
        std::memcpy(dec + 3 * u, full + 6 * u, 4 * sizeof(Acc));
    float* __restrict o = out.ptr<float>(v);
    for (int i = 0; i < w * ch; ++i)
      o[i] = static_cast<float>(dec[i]) * hs;
  }
}
}  // namespace

void pyrDownFloat(const cv::Mat& in, cv::Mat& out, cv::Mat& tmp)
{
  if (in.empty() || (in.type() != CV_32FC1 && in.type() != CV_32FC3))
    throw std::invalid_argument("pyrDownFloat needs a CV_32FC1 or CV_32FC3 image");
  pyrDownImpl<float, float>(in, out, tmp, CV_32F, 1.f);
}

void pyrDown8u(const cv::Mat& in, cv::Mat& out, cv::Mat& tmp)
{
  if (in.empty() || (in.type() != CV_8UC1 && in.type() != CV_8UC3))
    throw std::invalid_argument("pyrDown8u needs a CV_8UC1 or CV_8UC3 image");
  // Exact in 16 bits: a vertical sum is at most 16 x 255, a horizontal one 256 x 255 = 65280.
  pyrDownImpl<uchar, ushort>(in, out, tmp, CV_16U, 1.f / 256.f);
}

namespace
{
/// The valid readings (0, NaN and inf are none) of a depth image's row z [m], their mean, inverted, per
/// span [s u - s/2, s u + s/2) of the row (u in [0, n)); 0 where a span has none. Returns how many
/// spans have none.
int inverseDepthRow(const float* z, int cols, int s, int n, float* out)
{
  int none = 0;
  const int half = s / 2;
  const auto span = [&](int k) {
    float sum = 0.0f, count = 0.0f;
    for (int x = std::max(0, s * k - half); x < std::min(cols, s * k - half + s); ++x)
      if (z[x] > 0.0f && z[x] < std::numeric_limits<float>::infinity())
      {
        sum += z[x];
        count += 1.0f;
      }
    out[k] = count > 0.0f ? count / sum : 0.0f;
    none += count > 0.0f ? 0 : 1;
  };
  int u = 0;
#if CV_SIMD128
  if (s == 4)
  {
    // level 2 (640x480 at 160x120, the usual case), four spans at a time: their 16 readings loaded
    // de-interleaved, so that lane k of the j-th vector is span u + k's j-th reading; one division for
    // the four (the first span, over the image's edge, on its own)
    const cv::v_float32x4 zero = cv::v_setzero_f32(), one = cv::v_setall_f32(1.0f),
                          inf = cv::v_setall_f32(std::numeric_limits<float>::infinity());
    span(0);
    cv::v_float32x4 nones = zero;  // per lane, the spans without a reading
    for (u = 1; u + 4 <= n && 4 * u + 14 <= cols; u += 4)
    {
      cv::v_float32x4 d[4];
      cv::v_load_deinterleave(z + 4 * u - 2, d[0], d[1], d[2], d[3]);
      cv::v_float32x4 sum = zero, count = zero;
      for (const cv::v_float32x4& dj : d)
      {
        const cv::v_float32x4 valid = (dj > zero) & (dj < inf);  // NaN fails both
        sum += cv::v_select(valid, dj, zero);
        count += cv::v_select(valid, one, zero);
      }
      const cv::v_float32x4 some = count > zero;
      cv::v_store(out + u, cv::v_select(some, count / cv::v_select(some, sum, one), zero));
      nones += cv::v_select(some, zero, one);
    }
    none += static_cast<int>(cv::v_reduce_sum(nones));
  }
#endif
  for (; u < n; ++u)  // the rest (the image's last spans; levels 0 and 1), one span at a time
    span(u);
  return none;
}

/// Fills the zeros of `row` (no reading) linearly between the nearest readings on either side, or with
/// the nearest one beyond the last; false when the row has none.
bool fillRow(float* row, int n)
{
  int last = -1;  // the last reading's index
  for (int u = 0; u < n; ++u)
  {
    if (!(row[u] > 0.0f))
      continue;
    if (last < 0)
      std::fill(row, row + u, row[u]);  // before the first reading: that reading
    else
      for (int k = last + 1; k < u; ++k)
        row[k] = row[last] + (row[u] - row[last]) * static_cast<float>(k - last) / static_cast<float>(u - last);
    last = u;
  }
  if (last < 0)
    return false;
  std::fill(row + last + 1, row + n, row[last]);  // after the last reading: that reading
  return true;
}
}  // namespace

int inverseDepthAtLevel(const cv::Mat& depth, int level, cv::Size size, double fallback, cv::Mat& inverse)
{
  if (depth.type() != CV_32FC1)
    throw std::invalid_argument("a depth image must be CV_32FC1 [m], got " + std::to_string(depth.channels()) +
                                " channel(s) of depth " + std::to_string(depth.depth()));
  const int s = 1 << level;
  if (size.width <= 0 || size.height <= 0 || (size.width - 1) * s >= depth.cols || (size.height - 1) * s >= depth.rows)
    throw std::invalid_argument("inverseDepthAtLevel: the level's size does not fit the depth image");
  inverse.create(size, CV_32FC1);
  // The level's pixel (u, v) sits on the image's pixel (s u, s v) (pyramidIntrinsics halves c with the
  // size): its depth is the mean of the readings of row s v's columns [s u - s/2, s u + s/2), a
  // quarter of the image's readings at level 2. That is a reading every 2 mm at 1 m on a 640x480
  // camera, finer than an RGB-D camera's own depth resolution (its readings are not independent over
  // a few pixels); averaging more would not change eq. (22)'s 1/Z, and reading it all costs more than
  // the rest of the depth's terms.
  // A hole is filled from the readings around it: the inverse depth is affine across the image on a
  // plane, so along a row it is filled linearly between its nearest readings; a row without any takes
  // the nearest row's above it (below it, before the first), the constant depth an image without one.
  int missing = 0, last = -1;  // the last row with a reading
  const size_t bytes = static_cast<size_t>(size.width) * sizeof(float);
  for (int v = 0; v < size.height; ++v)
  {
    float* out = inverse.ptr<float>(v);
    const int none = inverseDepthRow(depth.ptr<float>(s * v), depth.cols, s, size.width, out);
    missing += none;
    if (none == 0 || (none < size.width && fillRow(out, size.width)))
    {
      for (int k = last + 1; k < v; ++k)  // the rows without a reading above, the first's only
        std::memcpy(inverse.ptr<float>(k), last < 0 ? out : inverse.ptr<float>(last), bytes);
      last = v;
    }
  }
  if (last < 0)
    inverse.setTo(static_cast<float>(fallback));
  for (int k = std::max(last, 0) + 1; last >= 0 && k < size.height; ++k)
    std::memcpy(inverse.ptr<float>(k), inverse.ptr<float>(last), bytes);
  return missing;
}

double pyramidVariance(int level)
{
  return (std::pow(4.0, level) - 1.0) / 3.0;
}
}  // namespace hbvs
