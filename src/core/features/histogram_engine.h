// The generic smoothed-histogram engine behind every histogram feature (intensity.cpp,
// hs_synth.cpp, hue_saturation.cpp, hog.cpp). A feature is a pixel model plugged into
// HistogramFeature<Model>: static dispatch, because the two cell passes below are the hot loop.
//
// Every histogram here is p(i) = 1/W sum_x w(x) phi(v(x) - i)   (eq. 16 / 25, 2-D for hs)
// with a per-pixel bin coordinate v(x), weight w(x) and W = sum_x w(x) (so sum_i p(i) = 1:
// Matusita's distance compares probability distributions). Differentiating (chain rule,
// eqs. 19 and 26, plus the derivative of the normaliser W):
//   dp(i)/dr = 1/W sum_x [w phi'(v-i) dv/dr + phi(v-i) dw/dr] - p(i)/W dW/dr.
// The distance of a cell, eq. (9), rho = sum_i (sqrt p(i) - sqrt p*(i))^2, has the exact derivative
//   drho/dr = sum_i g(i) dp(i)/dr,   g(i) = 1 - sqrt(p*(i) / p(i))
// which is eq. (14) without its constant factor N_c (a constant only rescales the gain).
// Substituting, the 1x6 row of a cell never needs the Nc x 6 matrix dp/dr:
//   L = 1/W sum_x [alpha(x) dv/dr + (beta(x) - gamma) dw/dr],
//   alpha = w sum_i g(i) phi'(v-i),  beta = sum_i g(i) phi(v-i),  gamma = sum_i g(i) p(i).
// So each cell costs two passes over its pixels: one for p, one for L.
//
// The rest bin (kRestBin with FeatureParams::hs_achromatic): each of a cell's N pixels also puts
// 1 - w into one more bin, so the cell's distribution is q(i) = 1/N sum_x w phi(v - i) and
// q_a = 1 - W / N, normalised by the constant N instead of W. The same derivation with N for W
// (no normaliser term) and the rest bin's dq_a/dr = -1/N sum_x dw/dr gives
//   L = 1/N sum_x [alpha(x) dv/dr + (beta(x) - g_a) dw/dr],   g_a = 1 - sqrt(q*_a / q_a):
// the same pixel pass with gamma replaced by g_a and 1/W by 1/N.
//
// Per-pixel derivatives come from the optical flow constraint (OFCE): an image quantity q that
// moves with the image has dq/dt = -grad(q) . xdot with xdot = L_x v (eq. 22, normalised
// coordinates, constant depth Z). Quantities built from the image gradient (HOG) also rotate
// and scale with the local flow: d(I_x)/dt = -(I_xx xdot + I_xy ydot) - (dxdot/dx I_x + dydot/dx I_y)
// (and likewise for I_y). Eqs. (31)-(32) keep only the first bracket; we keep both, which is the
// exact derivative (without the second term the rotation about the optical axis, which turns
// every gradient, is invisible to HOG).
// Every per-pixel derivative is thus  dq/dr = a Lx + b Ly + c1 M1 + c2 M2 + c3 M3 + c4 M4  with
//   Lx, Ly the rows of eq. (22), M1 = dLx/dx, M2 = dLx/dy, M3 = dLy/dx, M4 = dLy/dy.
// Along an image row (fixed y) these are polynomials in x, so a cell's row is accumulated from a
// few scalar sums per row, folded with y at the end of the row.
//
// A pixel model M provides
//   static constexpr bool kJoint (2-D histogram), kWeighted (w varies), kFlow (uses M1..M4),
//   kCyclic1, kCyclic2 (axis wrap-around), kRestBin (w in [0, 1], and FeatureParams::hs_achromatic
//     may give the cell's 1 - w mass a bin of its own: see "the rest bin" below);
//   void prepare(const cv::Mat& work, double sigma, const FeatureParams&, const CameraIntrinsics& cam,
//                int border): its planes of one image, given as float (BGR for colour features) at
//     the working pyramid level with intrinsics `cam`, still to be blurred by sigma px
//     (allocation-free once warm);
//   bool value(r, c, v1, v2, w): bin coordinate(s) and weight of pixel (r, c) (false: ignored);
//   void coef(r, c, d1, d2, dw): the derivative coefficients (Coef) of v1, v2 and w.
#pragma once

#include "hbvs/bspline.h"
#include "hbvs/feature.h"
#include "histogram_rows.h"

#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace hbvs
{
namespace features
{
/// Bin index maps for one histogram axis: clamped axes fold the B-spline mass falling outside
/// [0, n) onto the end bins (so every pixel contributes exactly weight w); cyclic axes wrap.
struct Axis
{
  int n = 0;
  bool cyclic = false;
  int lut[260];  // bins -1 .. n+1 -> index
  void init(int bins, bool cyc)
  {
    n = bins;
    cyclic = cyc;
    for (int i = -1; i <= n + 1; ++i)
      lut[i + 1] = cyclic ? ((i % n) + n) % n : std::min(std::max(i, 0), n - 1);
  }
  int operator()(int i) const { return lut[i + 1]; }
};

/// C1 smoothstep from 0 at lo to 1 at hi; ds its derivative.
inline double smoothstep(double s, double lo, double hi, double& ds)
{
  if (s <= lo)
  {
    ds = 0.0;
    return 0.0;
  }
  if (s >= hi)
  {
    ds = 0.0;
    return 1.0;
  }
  const double k = 1.0 / (hi - lo);
  const double t = (s - lo) * k;
  ds = 6.0 * t * (1.0 - t) * k;
  return t * t * (3.0 - 2.0 * t);
}

/// FeatureParams::hs_dark / hs_synth_dark = d: a pixel's colour fades out with its value V, by
/// smoothstep(V, low, low x kDarkFadeRise) with low = d x the image's mean V (relative, so that a
/// global illumination gain changes nothing). darkFadeLow is that low, 0 for d = 0 (off).
constexpr double kDarkFadeRise = 3.0;
inline double darkFadeLow(const cv::Mat& value, double d)
{
  return d > 0.0 ? d * cv::mean(value)[0] : 0.0;
}

/// Calls model.onDesired() before the desired image is prepared, for the models that have one
/// (hs_synth chooses its hue origin from the desired image).
template <class M>
inline auto notifyDesired(M& model, int) -> decltype(model.onDesired(), void())
{
  model.onDesired();
}
template <class M>
inline void notifyDesired(M&, long)
{
}

template <class M>
class HistogramFeature : public Feature
{
public:
  HistogramFeature(const FeatureParams& p, const CameraIntrinsics& cam);

  int size() const override { return static_cast<int>(cells_.size()); }
  const std::vector<cv::Rect>& cells() const override { return cells_; }

  void loadDesired(const cv::Mat& image) override;
  bool depthGradient() const override { return M::kFlow; }

  void restart() override
  {
    first_cost_ = -1.0;  // FeatureParams::robust_engage starts over
    engaged_ = false;
    released_ = false;
  }

  void computeFeature(const cv::Mat& image, FeatureResult& out) override;

  Eigen::MatrixXd desiredJacobian(int cell) const override
  {
    if (cell < 0 || cell >= size())
      throw std::invalid_argument("cell " + std::to_string(cell) + " out of range [0, " + std::to_string(size()) + ")");
    if (dstar_.empty())
      return {};
    Eigen::MatrixXd D(nbins_, 6);
    for (int i = 0; i < nbins_; ++i)
      for (int j = 0; j < 6; ++j)
        D(i, j) = dstar_[(static_cast<size_t>(cell) * nbins_ + i) * 6 + j];
    return D;
  }

  std::vector<double> desiredHistogram(int cell) const override
  {
    if (cell < 0 || cell >= size())
      throw std::invalid_argument("cell " + std::to_string(cell) + " out of range [0, " + std::to_string(size()) + ")");
    return std::vector<double>(pstar_.begin() + cell * nbins_, pstar_.begin() + (cell + 1) * nbins_);
  }

private:
  /// Runs `cells` over every cell, on all cores with parallel_cells (each cell writes only its own
  /// slots), then sums the cells' distances (rho_) and valid flags (valid_) into out, in cell order.
  template <class F>
  void runCells(const F& cells, FeatureResult& out) const
  {
    const int n = size();
    if (params_.parallel_cells)
      cv::parallel_for_(cv::Range(0, n), cells, n);
    else
      cells(cv::Range(0, n));
    for (int k = 0; k < n; ++k)
    {
      out.cost += rho_[k];
      out.valid_cells += valid_[k];
    }
  }

  /// FeatureParams::desired_bins: the histograms only, then per cell e = sqrt(p) - sqrt(p*) against
  /// the desired image's rows.
  void computeDesiredBins(FeatureResult& out);

  /// Cell k's per-bin residual e = sqrt(p) - sqrt(p*) (p_ holds its histogram) against L*: gc_[k] =
  /// L*' e (0 for an invalid cell). Returns |e|^2, the cell's Matusita distance.
  double nearTerms(int k, bool valid)
  {
    const double* p = &p_[k * nbins_];
    const double* ps = &pstar_[k * nbins_];
    const double* Ls = &lstar_[k * nbins_ * 6];
    Vector6 g = Vector6::Zero();
    double rho = 0.0;
    if (valid)
      for (int i = 0; i < nbins_; ++i)
      {
        const double e = std::sqrt(p[i]) - std::sqrt(ps[i]);
        rho += e * e;
        g.noalias() += e * Eigen::Map<const Vector6>(Ls + i * 6);
      }
    gc_[k] = g;
    return rho;
  }

  /// H = sum L*' L*, g = sum L*' e over the valid cells (valid_), in cell order; each cell's terms
  /// times weights[k] when given (FeatureParams::robust).
  void sumNearTerms(Matrix6& H, Vector6& g, const double* weights) const
  {
    H.setZero();
    g.setZero();
    for (size_t k = 0; k < cells_.size(); ++k)
      if (valid_[k])
      {
        const double w = weights ? weights[k] : 1.0;
        H += w * Hc_[k];
        g += w * gc_[k];
      }
  }

  /// FeatureParams::robust: out.weights, in two rounds. (1) From each cell's Hellinger distance
  /// sqrt(rho) over its sensitivity at the desired image (the norm of its per-bin rows L*: the
  /// motion the distance would mean, comparable from cell to cell). (2) Twice, from what of each
  /// cell's per-bin residual e the others' motion does not explain: with the weighted per-bin
  /// Gauss-Newton estimate d = (sum w L*'L*)^-1 sum w L*'e, |e - L* d|^2 = rho - 2 d'g + d'H d
  /// from the cell's own terms (no pass over the bins). A cell that sees something the desired
  /// image does not (an occluder) is not explained by any motion; a cell with more texture is.
  /// Returns whether the weights apply (FeatureParams::robust_engage): the weighted cost has fallen
  /// to robust_engage x the first frame's since setDesired (and then stays engaged) and not yet to
  /// robust_release x it (FeatureParams::robust_release; then they stop for the run); otherwise out
  /// is left unweighted (out.weights empty).
  bool weigh(FeatureResult& out);

  /// Bin coordinates and weights of every pixel of the grid, computed once per image (the two
  /// passes of every cell, and overlapping cells, read them): w = 0 marks an ignored pixel.
  void fillValues()
  {
    vals_.create(work_.height, work_.width, CV_32FC3);
    for (int r = border_; r < work_.height - border_; ++r)
    {
      float* o = vals_.ptr<float>(r);
      for (int c = border_; c < work_.width - border_; ++c)
      {
        double v1 = 0, v2 = 0, w = 0;
        if (!model_.value(r, c, v1, v2, w))
          w = 0.0;
        o[3 * c] = static_cast<float>(v1);
        o[3 * c + 1] = static_cast<float>(v2);
        o[3 * c + 2] = static_cast<float>(w);
      }
    }
  }

  /// How much the cell's histogram moves when the image moves: the mean over its pixels of
  /// (w |grad v| + |grad w|) / mean(w) [bins per px, plus relative weight change per px] (both
  /// axes for joint histograms). 0 on a uniform (or, for colour features, colourless) cell.
  double texture(const cv::Rect& rc) const
  {
    double sum = 0.0, W = 0.0;
    const double ix = 1.0 / work_.fx, iy = 1.0 / work_.fy;
    for (int r = rc.y; r < rc.y + rc.height; ++r)
    {
      const float* vr = vals_.ptr<float>(r);
      for (int c = rc.x; c < rc.x + rc.width; ++c)
      {
        const double w = vr[3 * c + 2];
        if (!(w > 0.0))
          continue;
        Coef d1, d2, dw;
        model_.coef(r, c, d1, d2, dw);
        // The coefficients are -(d/dx), -(d/dy) in normalised units: back to pixels.
        double g2 = d1.a * d1.a * ix * ix + d1.b * d1.b * iy * iy;
        if constexpr (M::kJoint)
          g2 += d2.a * d2.a * ix * ix + d2.b * d2.b * iy * iy;
        sum += w * std::sqrt(g2);
        if constexpr (M::kWeighted)
          sum += std::sqrt(dw.a * dw.a * ix * ix + dw.b * dw.b * iy * iy);
        W += w;
      }
    }
    return W > 0.0 ? sum / W : 0.0;
  }

  /// Pass 1: p(i) = 1/W sum w phi(v - i), accumulated on the padded grid `pad` (npad_), then
  /// folded onto the bins (clamped axes onto their end bins, cyclic ones around).
  /// accumulate: adds the B-spline votes of the pixels of rc into the padded bin grid `pad` (not cleared);
  /// returns their total weight W.
  double accumulate(const cv::Rect& rc, double* pad) const
  {
    double W = 0.0;
    const int np2 = np2_;
    for (int r = rc.y; r < rc.y + rc.height; ++r)
    {
      const float* vr = vals_.ptr<float>(r);
      for (int c = rc.x; c < rc.x + rc.width; ++c)
      {
        const double w = vr[3 * c + 2];
        if (!(w > 0.0))
          continue;
        const double v1 = vr[3 * c], v2 = vr[3 * c + 1];
        W += w;
        const SplineWeights s1 = splineWeights(v1);
        if constexpr (M::kJoint)
        {
          const SplineWeights s2 = splineWeights(v2);
          double* q = pad + (s1.i0 + 1) * np2 + (s2.i0 + 1);
          for (int a = 0; a < 3; ++a, q += np2)
          {
            const double wa = w * s1.w[a];
            q[0] += wa * s2.w[0];
            q[1] += wa * s2.w[1];
            q[2] += wa * s2.w[2];
          }
        }
        else
        {
          double* q = pad + (s1.i0 + 1);
          q[0] += w * s1.w[0];
          q[1] += w * s1.w[1];
          q[2] += w * s1.w[2];
        }
      }
    }
    return W;
  }

  /// Folds the padded grid onto the bins (cyclic or clamped axes) and normalises by W into p (with
  /// the rest bin: by the cell's N pixels, the rest bin holding 1 - W / N).
  void fold(const double* pad, double W, int N, double* p) const
  {
    std::fill(p, p + nbins_, 0.0);
    const int np2 = np2_, n1p = npad_ / np2, n2 = ax2_.n;
    for (int a = 0; a < n1p; ++a)
      for (int b = 0; b < np2; ++b)
        p[ax1_(a - 1) * n2 + (M::kJoint ? ax2_(b - 1) : 0)] += pad[a * np2 + b];
    if (rest_)
    {
      const double inv = 1.0 / N;
      for (int i = 0; i + 1 < nbins_; ++i)
        p[i] *= inv;
      p[nbins_ - 1] = std::max(0.0, 1.0 - W * inv);
    }
    else if (W > 0.0)
    {
      const double inv = 1.0 / W;
      for (int i = 0; i < nbins_; ++i)
        p[i] *= inv;
    }
  }

  /// The normalised histogram p of rc through the padded grid `pad` (scratch of npad_); returns W.
  double histogram(const cv::Rect& rc, double* p, double* pad) const
  {
    std::fill(pad, pad + npad_, 0.0);
    const double W = accumulate(rc, pad);
    fold(pad, W, rc.area(), p);
    return W;
  }

  /// Overlapping cells: the grid of blocks that the cells' edges cut the image into; each cell is a
  /// rectangle of whole blocks, so its histogram is the sum of theirs (fillBlocks), and each pixel is
  /// binned once instead of once per cell that holds it.
  void makeBlocks()
  {
    for (const cv::Rect& rc : cells_)
    {
      bx_.push_back(rc.x);
      bx_.push_back(rc.x + rc.width);
      by_.push_back(rc.y);
      by_.push_back(rc.y + rc.height);
    }
    for (std::vector<int>* e : {&bx_, &by_})
    {
      std::sort(e->begin(), e->end());
      e->erase(std::unique(e->begin(), e->end()), e->end());
    }
    const auto index = [](const std::vector<int>& e, int v) {
      return static_cast<int>(std::lower_bound(e.begin(), e.end(), v) - e.begin());
    };
    const int nx = static_cast<int>(bx_.size()) - 1, ny = static_cast<int>(by_.size()) - 1;
    std::vector<char> used(static_cast<size_t>(nx) * ny, 0);
    for (const cv::Rect& rc : cells_)
    {
      cell_blocks_.push_back({index(bx_, rc.x), index(bx_, rc.x + rc.width), index(by_, rc.y),
                              index(by_, rc.y + rc.height)});
      const std::array<int, 4>& b = cell_blocks_.back();
      for (int j = b[2]; j < b[3]; ++j)
        for (int i = b[0]; i < b[1]; ++i)
          used[static_cast<size_t>(j) * nx + i] = 1;
    }
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if (used[static_cast<size_t>(j) * nx + i])
          blocks_.push_back(j * nx + i);
    bpad_.assign(static_cast<size_t>(nx) * ny * npad_, 0.0);
    bw_.assign(static_cast<size_t>(nx) * ny, 0.0);
  }

  /// The padded grid and weight of every block of makeBlocks (nothing without overlapping cells).
  void fillBlocks()
  {
    if (blocks_.empty())
      return;
    const int nx = static_cast<int>(bx_.size()) - 1;
    const auto run = [&](const cv::Range& range) {
      for (int t = range.start; t < range.end; ++t)
      {
        const int b = blocks_[t], i = b % nx, j = b / nx;
        double* pad = &bpad_[static_cast<size_t>(b) * npad_];
        std::fill(pad, pad + npad_, 0.0);
        bw_[b] = accumulate(cv::Rect(bx_[i], by_[j], bx_[i + 1] - bx_[i], by_[j + 1] - by_[j]), pad);
      }
    };
    const int n = static_cast<int>(blocks_.size());
    if (params_.parallel_cells)
      cv::parallel_for_(cv::Range(0, n), run, size());
    else
      run(cv::Range(0, n));
  }

  /// histogram() of cell k, from its blocks when the cells overlap (the same sums in another order).
  double cellHistogram(int k, double* p, double* pad) const
  {
    if (blocks_.empty())
      return histogram(cells_[k], p, pad);
    std::fill(pad, pad + npad_, 0.0);
    const std::array<int, 4>& b = cell_blocks_[k];
    const int nx = static_cast<int>(bx_.size()) - 1;
    double W = 0.0;
    for (int j = b[2]; j < b[3]; ++j)
      for (int i = b[0]; i < b[1]; ++i)
      {
        const size_t q = static_cast<size_t>(j) * nx + i;
        const double* bp = &bpad_[q * npad_];
        for (int t = 0; t < npad_; ++t)
          pad[t] += bp[t];
        W += bw_[q];
      }
    fold(pad, W, cells_[k].area(), p);
    return W;
  }

  /// Distance of one cell, eq. (9), and its 1x6 interaction row.
  double cell(int k, const double* pstar, double wstar, double* p, double* gcoef, double* pad, Vector6& L,
              int& valid) const;

  /// dp(i)/dr of a cell of the image the values were filled from, with its histogram p and W
  /// (bins x 6, row-major into D): 1/W sum_x [w phi'(v - i) dv/dr + phi(v - i) dw/dr] - p(i)/W dW/dr.
  void binJacobian(const cv::Rect& rc, const double* p, double W, double* D);

  M model_;
  Axis ax1_, ax2_;
  int nbins_ = 0;            // with rest_ the last is the rest bin
  bool rest_ = false;        // M::kRestBin && FeatureParams::hs_achromatic: the rest bin (file comment)
  int np2_ = 1, npad_ = 0;  // padded bin grid: (bins + 3) x np2_ (np2_ = bins + 3 for joint histograms, else 1)
  int border_ = 0;
  std::vector<cv::Rect> cells_;
  std::vector<double> pstar_, wstar_, p_, gcoef_, pad_, xs_, ys_;
  std::vector<double> rho_;     // per cell: its distance (the cost's terms, summed in order)
  std::vector<double> dstar_;   // esm: per cell, dp*/dr (bins x 6, row-major)
  std::vector<RowSums> rows_;   // esm: per-bin row sums while computing dstar_ (setDesired)
  std::vector<Vector6> lb_;     // binJacobian's per-bin sums
  std::vector<char> touched_;   // binJacobian's bins of a row
  bool near_bins_ = false;      // FeatureParams::near_bins
  int robust_ = 0;              // robustType(FeatureParams::robust)
  double robust_engage_ = 1.0;  // FeatureParams::robust_engage
  double robust_c_ = 4.685;     // FeatureParams::effectiveRobustC
  double first_cost_ = -1.0;    // robust: the weighted cost of the first frame since setDesired
  double robust_release_ = 0.0; // FeatureParams::robust_release
  bool released_ = false;       // robust: the weights have stopped (FeatureParams::robust_release)
  bool engaged_ = false;        // robust: the weights apply (FeatureParams::robust_engage)
  std::vector<double> dist_, sorted_, sens_, w_;  // robust: the cells' distances, and robustCellWeights' scratch
  std::vector<double> lstar_;   // desired_bins, near_bins: per cell, d sqrt(p*)/dr (bins x 6, row-major)
  std::vector<Matrix6> Hc_;     // desired_bins: per cell, L*' L* of its bins
  std::vector<Vector6> gc_;     // desired_bins: per cell, L*' e this frame
  std::vector<char> valid_;     // per cell: its histogram is defined in both images
  std::vector<char> textured_;  // per cell of the desired image: texture() >= kMinCellTexture
  cv::Mat vals_;  // per pixel: v1, v2, w (CV_32FC3)
  // Overlapping cells (makeBlocks): block edges, each cell's block range [x0, x1) x [y0, y1), the
  // blocks some cell holds, and per block its padded grid and weight.
  std::vector<int> bx_, by_, blocks_;
  std::vector<std::array<int, 4>> cell_blocks_;
  std::vector<double> bpad_, bw_;
};

/// The factory of a registry row for pixel model M.
template <class M>
std::unique_ptr<Feature> makeHistogramFeature(const FeatureParams& params, const CameraIntrinsics& camera)
{
  return std::make_unique<HistogramFeature<M>>(params, camera);
}
}  // namespace features
}  // namespace hbvs

#include "histogram_engine_impl.h"
