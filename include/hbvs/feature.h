// Visual features of HBVS (section III-IV of Bateux & Marchand, RA-L 2017) and the
// photometric baseline (eqs. 4-6). All take cv::Mat images and return the stacked error and
// interaction matrix; no ROS.
#pragma once

#include "hbvs/types.h"

#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace hbvs
{
class Feature;
struct FeatureParams;

/// One row of the feature registry (src/core/features/registry.cpp): a new feature is one file
/// in src/core/features/ plus one row there, and its measured defaults config/features/<name>.yaml. Tests, the study, the benchmark and the scripts
/// iterate the registry instead of spelling names.
struct FeatureInfo
{
  const char* name;       ///< "intensity", "hs_synth", "hs", "hog", "photometric"
  bool colour;            ///< needs a colour (BGR) image
  bool histogram;         ///< a histogram feature (false: the photometric baseline)
  int default_bins;       ///< the paper's bins per axis (0: no bins)
  const char* summary;    ///< one line, with the paper's section or equations
  std::unique_ptr<Feature> (*create)(const FeatureParams&, const CameraIntrinsics&);
};

/// Every feature, in the order the documentation lists them.
const std::vector<FeatureInfo>& featureRegistry();
/// The row of `name`; throws std::invalid_argument naming the valid names otherwise.
const FeatureInfo& featureInfo(const std::string& name);
/// The registry's names, in order.
std::vector<std::string> featureNames();
/// The registry's histogram features (all but the photometric baseline), in order.
std::vector<std::string> histogramFeatureNames();
/// True for the features that need a colour (BGR) image; throws on an unknown name.
bool needsColour(const std::string& type);

/// Parameters of a feature. Defaults are the paper's where it gives them.
struct FeatureParams
{
  std::string type = "intensity";  ///< a name of featureRegistry()
  int bins = 0;              ///< bins per axis; 0 picks the registry's default_bins. Range [2, 256].
  int grid_rows = 6;         ///< cells along the image height, section III-D. Range [1, 64].
  int grid_cols = 6;         ///< cells along the image width. Range [1, 64].
  /// Each cell grows by this fraction of its size on every side, so that a cell keeps more of its
  /// pixels under larger motions (0: the paper's disjoint cells). Range [0, 0.5].
  double cell_overlap = 0.0;
  double depth = 0.8;        ///< constant scene depth Z of eq. (22) [m]. Range (0, inf).
  /// The depth in the interaction matrix (PositioningLoop): "constant" (`depth` everywhere, the
  /// paper's), "desired" (the depth image taken with the desired image, per pixel, for every frame:
  /// the desired interaction matrix's depth) or "current" (every frame's depth image). Pixels without a
  /// reading take their neighbours' (hbvs::inverseDepthAtLevel; `depth` if none has one).
  std::string interaction_depth = "constant";
  double blur_sigma = 2.0;   ///< Gaussian pre-smoothing of the input [px]; 0 disables. Range [0, 32] (12 px suits 1280x960).
  /// Work on the image reduced 2^level times (pyrDownFloat), with the intrinsics scaled and the
  /// rest of blur_sigma applied there: after a blur of sigma px the image holds no more detail
  /// than at that resolution. 0: full resolution; -1: the deepest level at which at least
  /// kMinWorkBlur px of blur remain and cells keep kMinAutoCell px (pyramidLevel). Range [-1, 4]; needs blur_sigma^2 >=
  /// pyramidVariance(level) (the blur the pyramid itself applies, in full-resolution px^2).
  /// Default -1, as config/servo.yaml: a blur under ~2.2 px stays at full resolution.
  int pyramid_level = -1;
  /// Histogram features: compute the cells on all cores (cv::parallel_for_); the result is the
  /// same to the last bit as on one thread. false: one thread, and no allocation once warm.
  bool parallel_cells = false;
  /// Histogram features, interaction matrix. false (the paper's): the derivative at the current
  /// image. true: ESM-like, the mean of the derivatives of the bins' square roots at the current and
  /// at the desired image (the latter computed once with the desired image), which second-order
  /// minimisation uses to widen the basin and straighten the path.
  bool esm = false;
  /// Histogram features, residual and interaction matrix. false (the paper's): one error per cell.
  /// true: the residual is every cell's per-bin vector sqrt(p) - sqrt(p*), whose squared norm is the
  /// cell's Matusita distance (eq. 9), with the interaction matrix of the desired image,
  /// d sqrt(p*)/dr = dp*/dr / (2 sqrt p*), computed once by setDesired: it does not vanish at the
  /// goal (the cell distance's derivative does, so near the goal its rows follow the image's noise)
  /// and does not change from frame to frame; each frame needs the histograms only. FeatureResult's
  /// error is then the cells' distances (for display), its L empty. Not with esm.
  bool desired_bins = false;
  /// Histogram features: also compute desired_bins' terms of each image (FeatureResult::H_near,
  /// g_near) next to the paper's, for the convergence rule's step to the goal and the law's switch near
  /// it (ControlParams::near_switch). Costs one bins x 6 product per cell; with desired_bins, whose own
  /// terms they are, it changes nothing.
  bool near_bins = false;
  /// A loop that the rule calls stalled goes on once, from where it is, with a grid one cell finer
  /// each way (stallRegrid; 6x6 -> 7x7) and the same desired image, before it reports the stall: a
  /// false minimum of one grid's cost is seldom one of the other's.
  bool stall_regrid = false;
  /// Coarse to fine: once the law's undamped step to the goal has said the verdict's tolerance for 5
  /// frames (PositioningLoop), the loop goes on once with a grid of refine_rows x refine_cols cells
  /// (refineGrid): the coarse grid's large cells keep the basin, the finer grid's small ones tell the
  /// goal more precisely. 0 (either), or a grid no finer than grid_rows x grid_cols: off. Range [0, 64].
  int refine_rows = 0;
  int refine_cols = 0;
  /// ... and only while the light gain of the current image against the desired one (lightGain) is
  /// within this of 1 (under another light the 8-bit rounding moves each grid's minimum differently).
  /// Range [0, 10].
  double refine_light = 0.02;
  /// The feature smooths its input with blur_sigma x blur_scale (effectiveBlur) at the pyramid level
  /// that blur_sigma chooses (a scale below 1 lowers the level so as not to blur more than asked).
  /// Range (0, 4].
  double blur_scale = 1.0;
  /// Error of a cell. false: its Matusita distance rho, eq. (9), as eq. (15) writes it, so the
  /// law minimises sum rho^2. true (default): the Hellinger distance sqrt(rho) smoothed at the
  /// origin, e = sqrt(rho + eps^2) - eps, so that far from the goal the law minimises sum rho --
  /// the total Matusita distance itself, whose residual grows linearly with the pose error and
  /// gives Gauss-Newton its full step -- while cells closer than eps behave like rho / (2 eps), a
  /// smooth residual whose Jacobian does not flip direction on image noise at convergence.
  bool hellinger = true;
  double hellinger_epsilon = 2e-3;  ///< eps above, in units of sqrt(rho). Range [0, 1].
  /// hs: hue is meaningless at low saturation, so each pixel is weighted by a C1 smoothstep of its
  /// saturation rising from 0 at hs_saturation_low to 1 at hs_saturation_high (range 0..1).
  double hs_saturation_low = 0.05;
  double hs_saturation_high = 0.2;
  /// hs_synth: where the hue circle is cut to make the gray value (H + S) / 2 of section IV-A3
  /// [deg]. A pixel whose hue crosses the cut jumps by half the gray range. 0 (default): the
  /// paper's (hue as HSV gives it); -1: the centre of the desired image's least populated 10 deg
  /// hue sector (saturation-weighted). The best cut depends on the scene (docs/archive/results-3f770bd.md: -1
  /// brings hs_synth home from the paper's start, and stalls a loop on coffee.png that 0 brings
  /// home). Range -1 or [0, 360).
  double hs_synth_hue_origin = 0.0;
  /// hs_synth: the hue term fades out over the last hs_synth_hue_fade degrees before the cut (a C1
  /// smoothstep of the distance to it, 1 at hs_synth_hue_fade away, 0 at the cut), so the
  /// synthesised image is continuous across the cut instead of jumping by half its range: a pixel
  /// whose hue crosses the cut moves (H + S) / 2 a little, not from one end of the histogram to the
  /// other, and the image gradient there (the interaction matrix) is that of a smooth image. Hues
  /// within the fade share gray levels with hues below it (the map is not one-to-one there).
  /// 30 (default; 15 makes the image steep at the cut, with false successes, and 20 stalls more
  /// runs: docs/archive/results-3f770bd.md); 0: the paper's jump. Range [0, 180] deg.
  double hs_synth_hue_fade = 30.0;
  /// hs: dark pixels count as colourless. HSV's hue and saturation divide by the pixel's chroma
  /// and value, so at dark pixels one gray level of rounding moves them by several bins: the 8-bit
  /// camera's rounding then biases and roughens the cost, most of all when the light falls (with
  /// float images the same runs end exactly at the goal). With hs_dark = d > 0 a pixel's weight
  /// is also a smoothstep of its value V, 0 below d x the image's mean V and 1 above 3 d x it (with
  /// its derivative in the interaction matrix). Relative to the mean: a global illumination gain
  /// changes nothing. 0.2 (default, with hs_achromatic: the dark pixels then count as colourless mass,
  /// and the false minima that dropping them left on other scenes are gone: docs/archive/results-3f770bd.md "hs's
  /// colourless share"); 0: the paper's weights. Range [0, 0.3].
  double hs_dark = 0.2;
  /// hs: every pixel counts. Each cell's histogram is normalised over its saturated pixels (their
  /// weights W), so the colourless part of a cell, and how much of the cell it is, is invisible:
  /// a view that slides off a coloured plane onto a gray or black background changes nothing in
  /// the cost until a cell has no colour left. With hs_achromatic a cell's N pixels share one
  /// distribution: q(i) = 1/N sum_x w(x) phi(v(x) - i) over the hue-saturation bins and one more
  /// bin, the colourless mass q_a = 1 - W / N (each pixel's 1 - w), differentiated with the rest
  /// (dq_a/dr = -1/N dW/dr). The validity of a cell (some colour in both images) is unchanged.
  /// true (default: docs/archive/results-3f770bd.md "hs's colourless share"); false: the paper's (eq. 18),
  /// normalised over the saturated pixels.
  bool hs_achromatic = true;
  /// hs_synth: dark pixels count as gray. HSV's saturation (max - min) / max and hue divide by the
  /// pixel's value and chroma, so at dark pixels a small change of colour (the texture moving by a
  /// fraction of a pixel) moves (H + S) / 2 by many gray levels: the synthesised image is steep and
  /// strongly curved there, the cost is rough near the goal, and the servo wanders a few tenths of
  /// a millimetre around it instead of settling (hbvs_study --trace; not the 8-bit rounding: with
  /// --float images it is no better). With hs_synth_dark = d > 0, hue and saturation are weighted by
  /// a smoothstep of the value V, 0 below d x the image's mean V and 1 above 3 d x it: relative to
  /// the mean, so a global illumination gain changes nothing. 0: the paper's (H + S) / 2. 0.2
  /// (default; with the hue fade and the overlapping cells it ends ~10x closer to the goal, 0.03 mm
  /// against 0.37 on the study's chelsea runs; docs/archive/results-3f770bd.md). Range [0, 0.3].
  double hs_synth_dark = 0.2;
  /// hog: pixels whose gradient norm is below max(hog_min_gradient, hog_relative_gradient x the
  /// mean gradient norm of the image's grid) are ignored: their orientation is noise and its
  /// derivative ~1/|grad|. The relative part scales with the illumination, so that a global
  /// illumination change does not change which pixels count. [gray levels / px], [-]
  double hog_min_gradient = 0.05;
  double hog_relative_gradient = 0.1;
  /// Histogram features: robust weights of the cells (an M-estimator; the paper's future work), so
  /// that cells which see something the desired image does not (an occluder, a specular patch, the
  /// scene's border) stop pulling. Each frame, every valid cell k gets a weight w_k from how far its
  /// distance is from what the others' motion explains (robustCellWeights: one-sided, only cells far
  /// above the median lose weight), and the law and the rule work with the weighted terms: H = L' W L,
  /// g = L' W e, the residual e' W e, the cost, and the per-bin near terms weighted by cell.
  /// "none" (the paper's), "tukey" (Tukey's biweight: a cell beyond the cut-off has weight 0),
  /// "huber" (weight c s / (d - median) beyond c s: never 0).
  std::string robust = "none";
  /// The M-estimator's constant c, in units of the distances' robust scale (robustCellWeights).
  /// -1 (default): the estimator's usual, 4.685 for Tukey's, 1.345 for Huber's (95 % efficiency for
  /// Gaussian residuals). Range -1 or (0, 100].
  double robust_c = -1.0;
  /// The weights apply once the weighted cost has fallen to this fraction of the first frame's since
  /// setDesired (and from then on): far from the goal every cell is far, and weighing them there
  /// changes the basin; an occluder needs them from the start (1). Range (0, 1].
  double robust_engage = 1.0;
  /// The weights stop once the weighted cost has fallen to this fraction of the first frame's (and
  /// from then on), and a loop that goes on with a finer grid after a stall goes on without them: far
  /// from the goal a few cells that see other content can turn the law away, near it the unweighted
  /// cost is the one whose minimum is the goal's. 0: never (an occluder needs the weights to the end).
  /// Range [0, 1), below robust_engage.
  double robust_release = 0.0;
  /// The desired image under the current image's light: below a light gain of `relight` (lightGain,
  /// the ratio of the images' means) the feature compares each image with the desired image as the
  /// camera would see it under that gain (relightImage: the expected rounding of gain x its value),
  /// derived again whenever the gain moves by more than 0.5 %: a dim 8-bit image's rounding is a bias
  /// the desired image's histograms do not see. For intensity and photometric, which are not invariant
  /// to the light, it would also compensate the light change itself. 0: off (the paper's). Range [0, 1].
  double relight = 0.0;

  /// Throws std::invalid_argument naming the first bad value and its valid range.
  void validate() const;
  int effectiveBins() const;
  /// Whether the loop goes on with a finer grid near the goal (refine_rows x refine_cols finer than
  /// grid_rows x grid_cols).
  bool refines() const;
  /// blur_sigma x blur_scale [px]: the blur the feature applies.
  double effectiveBlur() const;
  /// robust_c, or the estimator's usual constant when it is -1.
  double effectiveRobustC() const;
};

/// The robust scale's floor, as a fraction of the median distance (robustCellWeights): when the
/// cells agree closely (a median absolute deviation near 0) a cell only a little above the median
/// is not an outlier.
constexpr double kRobustScaleFloor = 0.25;

/// FeatureParams::robust's weights of n cells from their distances d (>= 0; valid[k] == 0: not a
/// cell, weight 0): m is the median and s = max(1.4826 x the median absolute deviation,
/// kRobustScaleFloor x m) the scale of the valid cells' distances, u = (d - m) / (c s); a cell with
/// u <= 0 has weight 1, above it "tukey" gives (1 - u^2)^2 for u < 1 and 0 beyond, "huber" 1 / u
/// for u > 1. One-sided because the distances are not signed: a cell closer to its desired histogram than
/// the median is never an outlier. Fewer than 3 valid cells: weight 1 each. `scratch` holds n
/// values (no allocation). type 0 none (all 1), 1 tukey, 2 huber (robustType).
void robustCellWeights(int type, double c, const double* d, const char* valid, int n, double* w, double* scratch);
/// 0 for "none", 1 for "tukey", 2 for "huber"; throws std::invalid_argument naming the valid names.
int robustType(const std::string& name);

/// The parameters a loop goes on with after a stall (FeatureParams::stall_regrid): one more row and
/// column of cells, and no further regrid.
FeatureParams stallRegrid(const FeatureParams& params);

/// The parameters a loop goes on with near the goal (FeatureParams::refine_rows, refine_cols): that
/// grid (never coarser than the current one) and no further refinement. The robust weights that
/// release far from the goal (robust_release) are off; those that engage near it (robust_engage < 1)
/// apply from the finer grid's first frame, which is near the goal.
FeatureParams refineGrid(const FeatureParams& params);

/// What a feature computes from one image (against the desired one).
struct FeatureResult
{
  /// n x 1 stacked error: the Matusita distance of every cell, eq. (9), or its square root
  /// (FeatureParams::hellinger) (histograms), or the
  /// mean squared intensity difference of every cell (photometric, for display only).
  Eigen::VectorXd error;
  /// n x 6 interaction matrix of `error`, eq. (17) (histograms only; empty for photometric,
  /// whose N x 6 matrix is never formed).
  Eigen::MatrixXd L;
  Matrix6 H = Matrix6::Zero();  ///< L^T L: Gauss-Newton Hessian of eq. (15) (or of eq. (5))
  Vector6 g = Vector6::Zero();  ///< L^T e: gradient term of eq. (15) (or of eq. (5))
  double residual = 0.0;        ///< e^T e of the residual that H and g are made of (H = L^T L, g = L^T e)
  bool error_is_residual = true;  ///< `error` is that residual (false: photometric, whose error is per-cell MSE)
  double cost = 0.0;            ///< sum of the cells' Matusita distances (histograms; weighted by `weights` with FeatureParams::robust) or mean squared difference (photometric)
  int valid_cells = 0;          ///< cells with a defined histogram in both images and texture in the desired one (kMinCellTexture)
  /// FeatureParams::near_bins: the per-bin residual's Gauss-Newton terms with the desired image's
  /// matrix (as desired_bins computes them) over the valid cells; has_near false otherwise.
  Matrix6 H_near = Matrix6::Zero();
  Vector6 g_near = Vector6::Zero();
  bool has_near = false;
  /// FeatureParams::robust: every cell's weight in [0, 1] (0 for an invalid cell) that H, g, the
  /// residual and the near terms were weighted with; empty without robust weights.
  Eigen::VectorXd weights;
};

/// A visual feature: set the desired image once, then compute the error and interaction
/// matrix for each current image. Not thread-safe; one instance per control loop. After the
/// first call at a given image size, compute() does not allocate.
class Feature
{
public:
  /// Throws std::invalid_argument on bad parameters or intrinsics.
  static std::unique_ptr<Feature> create(const FeatureParams& params, const CameraIntrinsics& camera);
  virtual ~Feature() = default;

  /// Sets the desired image I*. Image: CV_8U or CV_32F (0..255), gray or BGR as the feature
  /// needs, of the camera's size. Throws std::invalid_argument otherwise. Starts a new run (restart).
  void setDesired(const cv::Mat& image);
  bool hasDesired() const { return has_desired_; }
  /// Computes error and interaction matrix of `image` with respect to the desired image (under
  /// `image`'s light with FeatureParams::relight). Throws std::invalid_argument on an unsuitable
  /// image or when no desired image is set.
  void compute(const cv::Mat& image, FeatureResult& out);
  /// The light gain the desired image is compared under (FeatureParams::relight; 1: its own light).
  double light() const { return light_; }
  /// Starts a new run towards the same desired image: what a feature keeps from frame to frame of a
  /// run (FeatureParams::robust_engage's first cost and engagement) starts over, as after setDesired.
  /// A loop calls it when it starts again from wherever the camera is (the node's ~start).
  virtual void restart() {}
  /// Number of rows of the error vector.
  virtual int size() const = 0;
  /// Normalised histogram of cell `cell` of the desired image (empty for photometric), for
  /// inspection and tests. Bins are row-major (hue, saturation) for hs, then with hs_achromatic the
  /// colourless share of the cell.
  virtual std::vector<double> desiredHistogram(int cell) const
  {
    (void)cell;
    return {};
  }
  /// d p*(i) / dr of cell `cell` of the desired image: the derivative of its normalised histogram
  /// under a camera twist r (bins x 6, bins as desiredHistogram), computed by setDesired when
  /// FeatureParams::esm is set (empty otherwise, and for photometric).
  virtual Eigen::MatrixXd desiredJacobian(int cell) const
  {
    (void)cell;
    return {};
  }
  /// The cell rectangles [px].
  virtual const std::vector<cv::Rect>& cells() const = 0;

  const FeatureParams& params() const { return params_; }
  /// The camera of the input images.
  const CameraIntrinsics& camera() const { return camera_; }
  /// The camera of the working level (pyramidIntrinsics); the cells are in its pixels.
  const CameraIntrinsics& workCamera() const { return work_; }
  int pyramidLevel() const { return level_; }
  /// Checks type and size of an input image; throws std::invalid_argument naming what to fix.
  void checkImage(const cv::Mat& image, const char* what) const;
  /// Per-pixel depth in the interaction matrix (an RGB-D camera's registered depth): `depth` [m],
  /// CV_32FC1 of the camera's size, 0 / NaN / inf where there is no reading (REP 118), which falls back
  /// to FeatureParams::depth; empty: FeatureParams::depth everywhere (eq. 22 as the paper has it).
  /// `desired` true: the desired image's depth, for the terms computed at the desired image (the
  /// per-bin matrices of esm, desired_bins, near_bins): give it before setDesired. Else the depth of
  /// the current images, used by every compute until it is changed. Throws std::invalid_argument on
  /// a wrong type or size. Allocation-free once warm.
  void setDepth(const cv::Mat& depth, bool desired = false);
  /// The pixels of the working level without a reading in the last setDepth (of the current images;
  /// 0 without one), filled from their neighbours (hbvs::inverseDepthAtLevel).
  int depthMissing() const { return depth_missing_; }

protected:
  Feature(const FeatureParams& params, const CameraIntrinsics& camera);
  /// The desired image's terms from `image` (checked): what a feature keeps of I*. Does not start
  /// a new run (setDesired does): FeatureParams::relight calls it within a run.
  virtual void loadDesired(const cv::Mat& image) = 0;
  /// Whether the rows use the inverse depth's derivatives across the image (the flow's terms, hog), which
  /// setDepth then computes.
  virtual bool depthGradient() const { return false; }
  /// compute() once the desired image's light follows the current image's.
  virtual void computeFeature(const cv::Mat& image, FeatureResult& out) = 0;
  /// The input as float (BGR for colour features, else gray), reduced to the working level.
  /// Allocation-free once warm.
  const cv::Mat& workImage(const cv::Mat& image);
  FeatureParams params_;
  bool colour_ = false;  ///< the registry's colour flag of params_.type
  int level_ = 0;              ///< working pyramid level
  double work_sigma_ = 0.0;    ///< blur left to apply at the working level [px]
  CameraIntrinsics work_;      ///< intrinsics at the working level
  cv::Mat pyr_[5], pyr_tmp_[4];  ///< float input and its pyramid levels; scratch per level
  CameraIntrinsics camera_;
  bool has_desired_ = false;
  /// setDepth: the inverse depth [1/m] at the working level of the current images and of the
  /// desired one (CV_32FC1; empty: 1 / FeatureParams::depth everywhere).
  cv::Mat iz_, iz_desired_;
  cv::Mat izx_, izy_, izx_desired_, izy_desired_;  ///< their derivatives across the image (normalised x, y)
  int depth_missing_ = 0;

private:
  /// FeatureParams::relight: the desired image reloaded under `image`'s light when it has moved.
  void followLight(const cv::Mat& image);
  cv::Mat desired_image_, relit_;  ///< the desired image as set, and as relit (relight only)
  double desired_level_ = 0.0;     ///< the sum of its channels' means (lightGain's denominator)
  double light_ = 1.0;             ///< the gain the desired image is loaded under
};

/// FeatureParams::relight's desired image under a light `gain` (< 1), as a camera that rounds (8-bit,
/// `rounds`) would see the scene: an 8-bit desired image holds the scene's value within +-0.5, and
/// `out` (float) is the expected rounding of gain x that value over the interval; a float desired
/// image is scaled and rounded. Without rounding, the desired image scaled. Allocation-free once warm.
void relightImage(const cv::Mat& desired, double gain, bool rounds, cv::Mat& out);

/// The global illumination gain of `current` against `desired`: the ratio of their mean values.
double lightGain(const cv::Mat& desired, const cv::Mat& current);

/// Photometric baseline with access to the full N x 6 interaction matrix (for tests).
/// Rows follow the valid pixels in row-major order.
void photometricFull(const FeatureParams& params, const CameraIntrinsics& camera, const cv::Mat& image,
                     const cv::Mat& desired, Eigen::VectorXd& e, Eigen::MatrixXd& L);

/// A cell of the desired image whose feature value changes by less than this per pixel on
/// average (histograms: bins per px, photometric: gray levels per px) has nothing to see: it is
/// not valid, so that a textureless or colourless view is a fault, never a zero cost.
constexpr double kMinCellTexture = 0.01;

/// Blur [px at the working level] that pyramid_level = -1 leaves at least.
constexpr double kMinWorkBlur = 1.0;
/// Cell side [px at the working level, inside the border] that pyramid_level = -1 keeps at least
/// (so that a small image with a strong blur stays at full resolution).
constexpr int kMinAutoCell = 16;
/// The working pyramid level of `params` for width x height input images: pyramid_level, or for
/// -1 the deepest level (<= 4) that leaves >= kMinWorkBlur px of blur and cells of >= kMinAutoCell px.
/// (FeatureParams::validate refuses a level that blurs more than blur_sigma.)
int pyramidLevel(const FeatureParams& params, int width, int height);
/// The blur [px at the working level] applied after the pyramid: sqrt(sigma^2 - pyramidVariance) / 2^level.
double workBlur(const FeatureParams& params, int level);
/// The intrinsics of an image reduced `level` times by pyrDownFloat.
CameraIntrinsics pyramidIntrinsics(const CameraIntrinsics& camera, int level);

/// The cell rectangles of a grid over the usable image (a margin of `border` pixels, where
/// derivatives are not defined, is excluded).
std::vector<cv::Rect> cellGrid(int width, int height, int rows, int cols, double overlap, int border);
/// Margin [px at pyramid level `level`] a feature leaves at the image border for its filters.
int featureBorder(const FeatureParams& params, int level);
}  // namespace hbvs
