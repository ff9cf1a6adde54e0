// HistogramFeature<M>'s larger member functions (histogram_engine.h declares them; the maths is in
// that file's comment): the constructor, the desired image, one frame, the per-bin terms, the robust
// weights, one cell's distance and interaction row, the per-bin Jacobian. Included by
// histogram_engine.h only.
#pragma once

namespace hbvs
{
namespace features
{
template <class M>
HistogramFeature<M>::HistogramFeature(const FeatureParams& p, const CameraIntrinsics& cam) : Feature(p, cam)
{
  const int nb = params_.effectiveBins();
  near_bins_ = params_.near_bins;
  ax1_.init(nb, M::kCyclic1);
  ax2_.init(M::kJoint ? nb : 1, M::kCyclic2);
  rest_ = M::kRestBin && params_.hs_achromatic;
  nbins_ = (M::kJoint ? nb * nb : nb) + (rest_ ? 1 : 0);  // the rest bin last
  // Padded bin grids: a pixel's three B-spline bins per axis, i0 .. i0 + 2 with i0 in [-1, n - 1],
  // are at fixed offsets from i0 + 1 there, so the hot loops need no index map (Axis) per bin.
  np2_ = M::kJoint ? nb + 3 : 1;
  npad_ = (nb + 3) * np2_;
  border_ = featureBorder(params_, level_);
  const CameraIntrinsics& w = work_;
  cells_ = cellGrid(w.width, w.height, params_.grid_rows, params_.grid_cols, params_.cell_overlap, border_);
  const int n = static_cast<int>(cells_.size());
  pstar_.assign(static_cast<size_t>(n) * nbins_, 0.0);
  wstar_.assign(n, 0.0);
  textured_.assign(n, 0);
  // per-cell scratch, so that cells can run on several threads without sharing anything
  p_.assign(static_cast<size_t>(n) * nbins_, 0.0);
  gcoef_.assign(static_cast<size_t>(n) * nbins_, 0.0);
  pad_.assign(static_cast<size_t>(n) * npad_, 0.0);
  rho_.assign(n, 0.0);
  valid_.assign(n, 0);
  robust_ = robustType(params_.robust);
  robust_engage_ = params_.robust_engage;
  robust_release_ = params_.robust_release;
  robust_c_ = params_.effectiveRobustC();
  dist_.assign(n, 0.0);
  sens_.assign(n, 0.0);
  w_.assign(n, 0.0);
  sorted_.assign(n, 0.0);
  if (params_.cell_overlap > 0.0)
    makeBlocks();
  if (params_.esm || params_.desired_bins || near_bins_ || robust_)
  {
    dstar_.assign(static_cast<size_t>(n) * nbins_ * 6, 0.0);
    rows_.assign(static_cast<size_t>(nbins_), RowSums());
  }
  if (params_.desired_bins || near_bins_ || robust_)
  {
    lstar_.assign(static_cast<size_t>(n) * nbins_ * 6, 0.0);
    Hc_.assign(n, Matrix6::Zero());
    gc_.assign(n, Vector6::Zero());
  }
  xs_.resize(w.width);
  ys_.resize(w.height);
  for (int u = 0; u < w.width; ++u)
    xs_[u] = (u - w.cx) / w.fx;
  for (int v = 0; v < w.height; ++v)
    ys_[v] = (v - w.cy) / w.fy;
}

template <class M>
void HistogramFeature<M>::loadDesired(const cv::Mat& image)
{
  notifyDesired(model_, 0);
  model_.prepare(workImage(image), work_sigma_, params_, work_, border_);
  fillValues();
  fillBlocks();
  for (size_t k = 0; k < cells_.size(); ++k)
  {
    wstar_[k] = cellHistogram(static_cast<int>(k), &pstar_[k * nbins_], &pad_[k * npad_]);
    textured_[k] = texture(cells_[k]) >= kMinCellTexture;
    if (params_.esm || params_.desired_bins || near_bins_ || robust_)
      binJacobian(cells_[k], &pstar_[k * nbins_], wstar_[k], &dstar_[k * nbins_ * 6]);
    if (params_.desired_bins || near_bins_ || robust_)
    {
      // L* = d sqrt(p*)/dr = dp*/dr / (2 sqrt p*) (0 on empty bins), and the cell's H = L*' L*
      const double* D = &dstar_[k * nbins_ * 6];
      double* Ls = &lstar_[k * nbins_ * 6];
      const double* ps = &pstar_[k * nbins_];
      Matrix6 H = Matrix6::Zero();
      for (int i = 0; i < nbins_; ++i)
      {
        Eigen::Map<Vector6> row(Ls + i * 6);
        row = ps[i] > 1e-12 ? Vector6(Eigen::Map<const Vector6>(D + i * 6) / (2.0 * std::sqrt(ps[i])))
                            : Vector6::Zero();
        H.noalias() += row * row.transpose();
      }
      Hc_[k] = H;
      if (robust_)
        sens_[k] = std::sqrt(H.trace());
    }
  }
}

template <class M>
void HistogramFeature<M>::computeFeature(const cv::Mat& image, FeatureResult& out)
{
  model_.prepare(workImage(image), work_sigma_, params_, work_, border_);
  const int n = size();
  out.error.resize(n);
  out.valid_cells = 0;
  out.cost = 0.0;
  fillValues();
  fillBlocks();
  if (params_.desired_bins)
  {
    computeDesiredBins(out);
    return;
  }
  out.L.resize(n, 6);
  out.error_is_residual = true;
  // Each cell writes only its own error, row and scratch: the cells may run on several threads
  // (parallel_cells) and the result is the same to the last bit; the sums below run in order.
  const auto cells = [&](const cv::Range& range) {
    for (int k = range.start; k < range.end; ++k)
    {
      Vector6 row;
      int valid = 0;
      double rho = cell(static_cast<int>(k), &pstar_[k * nbins_], textured_[k] ? wstar_[k] : 0.0, &p_[k * nbins_],
                        &gcoef_[k * nbins_], &pad_[k * npad_], row, valid);
      rho_[k] = rho;
      valid_[k] = static_cast<char>(valid);
      if (near_bins_ || robust_)
        nearTerms(k, valid != 0);
      if (params_.hellinger)
      {
        // e = sqrt(rho + eps^2) - eps, de/dr = drho/dr / (2 sqrt(rho + eps^2)).
        const double eps = params_.hellinger_epsilon;
        const double s = std::sqrt(rho + eps * eps);
        row = s > 1e-12 ? Vector6(row / (2.0 * s)) : Vector6::Zero();
        rho = s - eps;
      }
      out.error[k] = rho;
      out.L.row(k) = row.transpose();
    }
  };
  runCells(cells, out);
  if (robust_ && weigh(out))
  {
    // FeatureParams::robust: H = L' W L, g = L' W e, the residual e' W e
    out.H.setZero();
    out.g.setZero();
    out.residual = 0.0;
    for (int k = 0; k < n; ++k)
    {
      const double w = out.weights[k];
      if (w <= 0.0)
        continue;
      const auto row = out.L.row(k);
      out.H.noalias() += w * row.transpose() * row;
      out.g.noalias() += (w * out.error[k]) * row.transpose();
      out.residual += w * out.error[k] * out.error[k];
    }
  }
  else
  {
    out.weights.resize(0);  // (also when robust is not engaged yet)
    out.H.noalias() = out.L.transpose() * out.L;
    out.g.noalias() = out.L.transpose() * out.error;
    out.residual = out.error.squaredNorm();
  }
  out.has_near = near_bins_;
  if (out.has_near)
    sumNearTerms(out.H_near, out.g_near, out.weights.size() ? out.weights.data() : nullptr);
}

template <class M>
void HistogramFeature<M>::computeDesiredBins(FeatureResult& out)
{
  out.L.resize(0, 6);
  out.error_is_residual = false;
  const auto cells = [&](const cv::Range& range) {
    for (int k = range.start; k < range.end; ++k)
    {
      const double W = cellHistogram(k, &p_[k * nbins_], &pad_[k * npad_]);
      const bool valid = W > 1e-9 && textured_[k] && wstar_[k] > 1e-9;
      const double rho = nearTerms(k, valid);
      rho_[k] = rho;
      valid_[k] = static_cast<char>(valid);
      out.error[k] = rho;
    }
  };
  runCells(cells, out);
  if (robust_ && weigh(out))
    sumNearTerms(out.H, out.g, out.weights.data());
  else
  {
    out.weights.resize(0);
    sumNearTerms(out.H, out.g, nullptr);
  }
  out.residual = out.cost;  // the squared norm of the per-bin residual (weighted by cell: weigh's cost)
  // these are the near-goal terms themselves (NearGoalSwitch, the convergence rule's step)
  out.H_near = out.H;
  out.g_near = out.g;
  out.has_near = true;
}

template <class M>
bool HistogramFeature<M>::weigh(FeatureResult& out)
{
  if (released_)
  {
    out.weights.resize(0);
    return false;
  }
  const int n = size();
  double* w = w_.data();
  for (int k = 0; k < n; ++k)
    dist_[k] = sens_[k] > 1e-12 ? std::sqrt(std::max(0.0, rho_[k])) / sens_[k] : 0.0;
  robustCellWeights(robust_, robust_c_, dist_.data(), valid_.data(), n, w, sorted_.data());
  for (int round = 0; round < 2; ++round)
  {
    Matrix6 H;
    Vector6 g;
    sumNearTerms(H, g, w);
    const Eigen::LDLT<Matrix6> ldlt(H);
    if (ldlt.info() != Eigen::Success || !(H.trace() > 0.0))
      break;
    const Vector6 d = ldlt.solve(g);
    if (!d.allFinite())
      break;
    for (int k = 0; k < n; ++k)
      dist_[k] = valid_[k] ? std::sqrt(std::max(0.0, rho_[k] - 2.0 * d.dot(gc_[k]) + d.dot(Hc_[k] * d))) : 0.0;
    robustCellWeights(robust_, robust_c_, dist_.data(), valid_.data(), n, w, sorted_.data());
  }
  // the cost the weighted law descends (NearGoalSwitch compares it with the first frame's)
  double cost = 0.0;
  for (int k = 0; k < n; ++k)
    cost += w[k] * rho_[k];
  if (first_cost_ < 0.0)
    first_cost_ = cost;
  if (!engaged_ && (robust_engage_ >= 1.0 || cost <= robust_engage_ * first_cost_))
    engaged_ = true;
  if (robust_release_ > 0.0 && cost <= robust_release_ * first_cost_)
    released_ = true;  // FeatureParams::robust_release: from here on, unweighted
  if (!engaged_ || released_)
  {
    out.weights.resize(0);
    return false;
  }
  out.weights = Eigen::Map<const Eigen::VectorXd>(w, n);  // allocates once, the first time
  out.cost = cost;
  return true;
}

template <class M>
double HistogramFeature<M>::cell(int k, const double* pstar, double wstar, double* p, double* gcoef, double* pad, Vector6& L,
            int& valid) const
{
  L.setZero();
  const cv::Rect& rc = cells_[k];
  const double W = cellHistogram(k, p, pad);
  // A cell whose histogram is undefined in either image (hs: no saturated pixel; hog: no
  // gradient) carries no information: zero error, zero row; counted out of valid_cells.
  if (!(W > 1e-9) || !(wstar > 1e-9))
    return 0.0;
  ++valid;
  double rho = 0.0, gamma = 0.0;
  for (int i = 0; i < nbins_; ++i)
  {
    const double sp = std::sqrt(p[i]), sq = std::sqrt(pstar[i]);
    rho += (sp - sq) * (sp - sq);
    // Empty bin: p = 0 and every phi' = 0 with it, so the term vanishes; near-empty bins stay
    // finite because dp/dr ~ sqrt(p) at the edge of the B-spline support.
    gcoef[i] = p[i] > 1e-14 ? 1.0 - sq / sp : 0.0;
    gamma += gcoef[i] * p[i];
  }
  if (rest_)
    gamma = gcoef[nbins_ - 1];  // the rest bin's -dw/dr takes the normaliser's place (file comment)
  // g on the padded grid (each padded bin holds the g of the bin it folds onto)
  const int np2 = np2_, n1p = npad_ / np2_, n2 = ax2_.n;
  for (int a = 0; a < n1p; ++a)
    for (int b = 0; b < np2; ++b)
      pad[a * np2 + b] = gcoef[ax1_(a - 1) * n2 + (M::kJoint ? ax2_(b - 1) : 0)];
  const double* g = pad;
  const double iz = 1.0 / params_.depth;
  // the rows, with the constant depth or each pixel's own (Feature::setDepth), each its own loop
  const auto rows = [&](auto per_pixel) {
    constexpr bool kDepth = decltype(per_pixel)::value;
    for (int r = rc.y; r < rc.y + rc.height; ++r)
    {
      RowSums rs;
      const float* vr = vals_.ptr<float>(r);
      const DepthRow zr(iz_, izx_, izy_, r);
      for (int c = rc.x; c < rc.x + rc.width; ++c)
      {
        const double w = vr[3 * c + 2];
        if (!(w > 0.0))
          continue;
        const double v1 = vr[3 * c], v2 = vr[3 * c + 1];
        Coef d1, d2, dw;
        model_.coef(r, c, d1, d2, dw);
        const SplineWeights s1 = splineWeights(v1);
        double alpha1 = 0, alpha2 = 0, beta = 0;
        if constexpr (M::kJoint)
        {
          // alpha1 = s1.dw' G s2.w, alpha2 = s1.w' G s2.dw, beta = s1.w' G s2.w over the 3x3 bins G
          const SplineWeights s2 = splineWeights(v2);
          const double* q = g + (s1.i0 + 1) * np2 + (s2.i0 + 1);
          for (int a = 0; a < 3; ++a, q += np2)
          {
            const double tw = q[0] * s2.w[0] + q[1] * s2.w[1] + q[2] * s2.w[2];
            const double td = q[0] * s2.dw[0] + q[1] * s2.dw[1] + q[2] * s2.dw[2];
            alpha1 += s1.dw[a] * tw;
            beta += s1.w[a] * tw;
            alpha2 += s1.w[a] * td;
          }
        }
        else
        {
          const double* q = g + (s1.i0 + 1);
          const double g0 = q[0], g1 = q[1], g2 = q[2];
          alpha1 = g0 * s1.dw[0] + g1 * s1.dw[1] + g2 * s1.dw[2];
          if constexpr (M::kWeighted)
            beta = g0 * s1.w[0] + g1 * s1.w[1] + g2 * s1.w[2];
        }
        double izp[3];
        addPixelTerm<M, kDepth>(rs, alpha1 * w, alpha2 * w, beta - gamma, d1, d2, dw, xs_[c],
                                kDepth ? zr.template at<M::kFlow>(c, izp) : nullptr);
      }
      if constexpr (kDepth)
        rs.foldDepth(ys_[r], L);
      else
        rs.fold(ys_[r], iz, L);
    }
  };
  if (iz_.empty())
    rows(std::false_type());
  else
    rows(std::true_type());
  L /= rest_ ? static_cast<double>(rc.area()) : W;
  if (params_.esm)
  {
    // ESM-like: the derivative of sqrt(p) replaced by the mean of the current one and the desired
    // image's. drho/dr = sum_i 2 (sqrt p_i - sqrt p*_i) d sqrt(q_i)/dr; at the desired image
    // d sqrt(p*_i)/dr = dp*_i/dr / (2 sqrt p*_i), so its part is sum_i (sqrt(p_i / p*_i) - 1) dp*_i/dr.
    const double* D = dstar_.data() + (&pstar[0] - pstar_.data()) * 6;
    Vector6 Ls = Vector6::Zero();
    for (int i = 0; i < nbins_; ++i)
      if (pstar[i] > 1e-14)
      {
        const double c = std::sqrt(p[i] / pstar[i]) - 1.0;
        for (int j = 0; j < 6; ++j)
          Ls[j] += c * D[i * 6 + j];
      }
    L = 0.5 * (L + Ls);
  }
  return rho;
}

template <class M>
void HistogramFeature<M>::binJacobian(const cv::Rect& rc, const double* p, double W, double* D)
{
  std::fill(D, D + static_cast<size_t>(nbins_) * 6, 0.0);
  if (!(W > 1e-9))
    return;
  const double iz = 1.0 / params_.depth;
  const int n2 = ax2_.n;
  // loadDesired only (setDesired, and FeatureParams::relight within a run): warm after the first
  std::vector<Vector6>& Lb = lb_;
  Lb.assign(nbins_, Vector6::Zero());
  Vector6 LW = Vector6::Zero();
  std::vector<char>& touched = touched_;
  touched.assign(nbins_, 0);
  for (int r = rc.y; r < rc.y + rc.height; ++r)
  {
    std::fill(rows_.begin(), rows_.end(), RowSums());
    std::fill(touched.begin(), touched.end(), 0);
    RowSums rw;
    const float* vr = vals_.ptr<float>(r);
    const DepthRow zr(iz_desired_, izx_desired_, izy_desired_, r);  // the desired image's depth
    for (int c = rc.x; c < rc.x + rc.width; ++c)
    {
      const double w = vr[3 * c + 2];
      if (!(w > 0.0))
        continue;
      const double v1 = vr[3 * c], v2 = vr[3 * c + 1];
      Coef d1, d2, dw;
      model_.coef(r, c, d1, d2, dw);
      const SplineWeights s1 = splineWeights(v1);
      const double x = xs_[c];
      double izp[3];
      const double* pz = zr.template at<M::kFlow>(c, izp);
      auto add = [&](int bin, double a1, double a2, double b) {
        // per-pixel derivative of w phi(v - i)
        addPixelTerm<M>(rows_[bin], a1, a2, b, d1, d2, dw, x, pz);
        touched[bin] = 1;
      };
      if constexpr (M::kJoint)
      {
        const SplineWeights s2 = splineWeights(v2);
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b)
            add(ax1_(s1.i0 + a) * n2 + ax2_(s2.i0 + b), w * s1.dw[a] * s2.w[b], w * s1.w[a] * s2.dw[b],
                M::kWeighted ? s1.w[a] * s2.w[b] : 0.0);
      }
      else
      {
        for (int a = 0; a < 3; ++a)
          add(ax1_(s1.i0 + a), w * s1.dw[a], 0.0, M::kWeighted ? s1.w[a] : 0.0);
      }
      if constexpr (M::kWeighted)
      {
        rw.add(dw, x);
        if (pz)
          rw.addDepth(dw, x, izp[0]);
        if constexpr (M::kFlow)
        {
          rw.addFlow(dw, x);
          if (pz)
            rw.addFlowDepth(dw, x, izp[0], izp[1], izp[2]);
        }
      }
    }
    for (int i = 0; i < nbins_; ++i)
      if (touched[i])
      {
        if (zr)
          rows_[i].foldDepth(ys_[r], Lb[i]);
        else
          rows_[i].fold(ys_[r], iz, Lb[i]);
      }
    if constexpr (M::kWeighted)
    {
      if (zr)
        rw.foldDepth(ys_[r], LW);
      else
        rw.fold(ys_[r], iz, LW);
    }
  }
  if (rest_)
  {
    // normalised by the constant N; the rest bin's dq_a/dr = -1/N dW/dr
    const double inv = 1.0 / rc.area();
    for (int i = 0; i + 1 < nbins_; ++i)
      for (int j = 0; j < 6; ++j)
        D[i * 6 + j] = Lb[i][j] * inv;
    for (int j = 0; j < 6; ++j)
      D[(nbins_ - 1) * 6 + j] = -LW[j] * inv;
    return;
  }
  for (int i = 0; i < nbins_; ++i)
    for (int j = 0; j < 6; ++j)
      D[i * 6 + j] = (Lb[i][j] - p[i] * LW[j]) / W;
}
}  // namespace features
}  // namespace hbvs
