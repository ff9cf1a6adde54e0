#include "hbvs/config.h"
#include "hbvs/check.h"
#include "hbvs/positioning_loop.h"

#include <algorithm>
#include <stdexcept>

namespace hbvs
{
void YamlParams::load(const std::string& file)
{
  YAML::Node root;
  try
  {
    root = YAML::LoadFile(file);
  }
  catch (const YAML::Exception& e)
  {
    throw std::invalid_argument("cannot read the configuration " + file + ": " + e.what());
  }
  if (root.IsNull())
    return;  // an empty file
  if (!root.IsMap())
    throw std::invalid_argument("the configuration " + file + " is not a mapping of keys to values");
  for (const auto& kv : root)
  {
    const std::string key = kv.first.as<std::string>();
    values_[key] = kv.second;
    origin_[key] = file;
  }
}

void YamlParams::set(const std::string& key, const std::string& value)
{
  if (key.empty())
    throw std::invalid_argument("an empty key (set KEY=VALUE)");
  values_[key] = YAML::Load(value);
  origin_[key] = "set " + key + "=" + value;
}

bool YamlParams::has(const std::string& key) const
{
  return values_.count(key) != 0;
}

template <class T>
T YamlParams::get(const std::string& key, const char* type) const
{
  const auto it = values_.find(key);
  if (it == values_.end())
    throw std::invalid_argument("key " + key + " is missing: config/servo.yaml, config/tuning/*.yaml and " +
                                "config/features/<feature>.yaml hold every key");
  try
  {
    if (!it->second.IsScalar())
      throw YAML::Exception(YAML::Mark::null_mark(), "not a scalar");
    return it->second.as<T>();
  }
  catch (const YAML::Exception&)
  {
    throw std::invalid_argument("key " + key + " (" + origin_.at(key) + ") is not " + type);
  }
}

double YamlParams::number(const std::string& key) const
{
  return get<double>(key, "a number");
}

int YamlParams::integer(const std::string& key) const
{
  return get<int>(key, "an integer");
}

bool YamlParams::flag(const std::string& key) const
{
  return get<bool>(key, "true or false");
}

std::string YamlParams::text(const std::string& key) const
{
  return get<std::string>(key, "a text");
}

std::vector<std::string> YamlParams::keys() const
{
  std::vector<std::string> out;
  for (const auto& kv : values_)
    out.push_back(kv.first);
  return out;
}

namespace
{
/// `first`, and for the feature keys it lacks `second`.
class FeatureLayer : public ParamSource
{
public:
  FeatureLayer(const ParamSource& first, const ParamSource& second) : first_(first), second_(second) {}
  bool has(const std::string& key) const override { return first_.has(key) || second_.has(key); }
  double number(const std::string& key) const override { return from(key).number(key); }
  int integer(const std::string& key) const override { return from(key).integer(key); }
  bool flag(const std::string& key) const override { return from(key).flag(key); }
  std::string text(const std::string& key) const override { return from(key).text(key); }

private:
  const ParamSource& from(const std::string& key) const
  {
    const auto& keys = featureKeys();
    const bool feature_key = std::find(keys.begin(), keys.end(), key) != keys.end();
    return !feature_key || first_.has(key) ? first_ : second_;
  }
  const ParamSource& first_;
  const ParamSource& second_;
};

/// Reads keys into fields: every key (whole), or only those `p` has (partial).
struct Reader
{
  const ParamSource& p;
  bool partial;
  bool wants(const std::string& key) const { return !partial || p.has(key); }
  void number(const std::string& key, double& v) const
  {
    if (wants(key))
      v = p.number(key);
  }
  void integer(const std::string& key, int& v) const
  {
    if (wants(key))
      v = p.integer(key);
  }
  void flag(const std::string& key, bool& v) const
  {
    if (wants(key))
      v = p.flag(key);
  }
  void text(const std::string& key, std::string& v) const
  {
    if (wants(key))
      v = p.text(key);
  }
  /// One of `valid`; throws naming them (`meaning`).
  bool choice(const std::string& key, const std::vector<std::string>& valid, const std::string& meaning,
              std::string& v) const
  {
    if (!wants(key))
      return false;
    v = p.text(key);
    if (std::find(valid.begin(), valid.end(), v) == valid.end())
      throw std::invalid_argument("key " + key + " = '" + v + "': valid are " + meaning);
    return true;
  }
};

void readFeature(const Reader& r, FeatureParams& f)
{
  r.text("feature", f.type);
  r.integer("bins", f.bins);
  r.integer("grid_rows", f.grid_rows);
  r.integer("grid_cols", f.grid_cols);
  r.number("cell_overlap", f.cell_overlap);
  r.number("depth", f.depth);
  r.text("interaction_depth", f.interaction_depth);
  r.number("blur_sigma", f.blur_sigma);
  r.number("blur_scale", f.blur_scale);
  r.integer("pyramid_level", f.pyramid_level);
  r.flag("parallel_cells", f.parallel_cells);
  std::string matrix;
  if (r.choice("interaction_matrix", {"current", "esm", "desired_bins"}, "current (the paper's), esm, desired_bins", matrix))
  {
    f.esm = matrix == "esm";
    f.desired_bins = matrix == "desired_bins";
  }
  r.flag("near_bins", f.near_bins);
  r.flag("hellinger", f.hellinger);
  r.number("hellinger_epsilon", f.hellinger_epsilon);
  r.number("hs_saturation_low", f.hs_saturation_low);
  r.number("hs_saturation_high", f.hs_saturation_high);
  r.number("hs_synth_hue_origin", f.hs_synth_hue_origin);
  r.number("hs_dark", f.hs_dark);
  r.flag("hs_achromatic", f.hs_achromatic);
  r.number("hs_synth_dark", f.hs_synth_dark);
  r.number("hs_synth_hue_fade", f.hs_synth_hue_fade);
  r.text("robust", f.robust);
  r.number("robust_c", f.robust_c);
  r.number("robust_engage", f.robust_engage);
  r.number("robust_release", f.robust_release);
  r.flag("stall_regrid", f.stall_regrid);
  r.integer("refine_rows", f.refine_rows);
  r.integer("refine_cols", f.refine_cols);
  r.number("refine_light", f.refine_light);
  r.number("relight", f.relight);
  r.number("hog_min_gradient", f.hog_min_gradient);
  r.number("hog_relative_gradient", f.hog_relative_gradient);
}

void readControl(const Reader& r, ControlParams& c)
{
  r.number("gain", c.lambda);
  r.number("mu", c.mu);
  r.number("max_linear", c.max_linear);
  r.number("max_angular", c.max_angular);
  r.number("trust_angular", c.trust_angular);
  r.flag("saturation_damping", c.saturation_damping);
  r.number("model_memory", c.model_memory);
  std::string damping;
  if (r.choice("damping", {"fixed", "adaptive"}, "fixed (the paper's law), adaptive", damping))
    c.damping.adaptive = damping == "adaptive";
  r.number("damping_engage", c.damping.engage);
  r.number("mu_min", c.damping.mu_min);
  r.number("mu_max", c.damping.mu_max);
  r.number("mu_decrease", c.damping.decrease);
  r.number("mu_increase", c.damping.increase);
  r.flag("damping_rise", c.damping.rise);
  r.number("near_switch", c.near_switch);
  r.number("near_release", c.near_release);
  r.number("near_step_switch", c.near_step_switch);
  r.number("near_linear", c.near_linear);
  r.number("near_angular", c.near_angular);
}

void readConvergence(const Reader& r, ConvergenceParams& m)
{
  r.number("tolerance_linear", m.tolerance_linear);
  r.number("tolerance_angular", m.tolerance_angular);
  r.integer("verdict_frames", m.window);
  r.number("settled_linear", m.settled_linear);
  r.number("settled_angular", m.settled_angular);
  r.number("min_valid_fraction", m.min_valid_fraction);
  r.flag("hold", m.hold);
}

void readPath(const Reader& r, PathParams& k)
{
  r.number("forward_speed", k.forward_speed);
  r.number("keyframe_min_time", k.min_time);
  r.number("keyframe_max_time", k.max_time);
  r.number("keyframe_switch_ratio", k.switch_ratio);
  r.number("keyframe_end_time", k.end_time);
  r.number("keyframe_min_yaw_confidence", k.min_yaw_confidence);
  r.number("keyframe_lookahead", k.lookahead);
  r.number("keyframe_lost_confidence", k.lost_confidence);
  r.number("keyframe_decision_cells", k.decision_cells);
  r.flag("keyframe_feedforward", k.feedforward);
  r.flag("keyframe_compensate_forward", k.compensate_forward);
  r.number("recording_speed", k.recording_speed);
}
}  // namespace

const std::vector<std::string>& featureKeys()
{
  static const std::vector<std::string> keys{"cell_overlap",   "near_bins",     "stall_regrid", "blur_scale",
                                             "robust",         "robust_engage", "robust_release", "trust_angular",
                                             "relight",        "refine_rows",   "refine_cols",  "refine_light"};
  return keys;
}

std::string featureFile(const std::string& config_dir, const std::string& type)
{
  featureInfo(type);  // throws naming the valid features
  return config_dir + "/features/" + type + ".yaml";
}

namespace
{
void readInto(const Reader& r, ServoSettings& s)
{
  readFeature(r, s.feature);
  readControl(r, s.control);
  std::string law;
  if (r.choice("law", {"hbvs", "paper"}, "hbvs (the parameters as set), paper (the paper's literal law: hbvs::usePaperLaw)",
               law) &&
      law == "paper")
    usePaperLaw(s.feature, s.control);
  std::string robot;
  if (r.choice("robot", {"gantry", "pioneer"}, "gantry, pioneer", robot))
  {
    s.pioneer = robot == "pioneer";
    s.control.dof_mask = {true, true, true, true, true, true};
    if (s.pioneer)
      s.control.dof_mask = {false, false, false, false, true, false};  // the yaw rate only (paper, V-C)
  }
  readConvergence(r, s.convergence);
  r.number("max_linear_acceleration", s.limits.max_linear_acceleration);
  r.number("max_angular_acceleration", s.limits.max_angular_acceleration);
  r.number("ramp_time", s.limits.ramp_time);
  r.integer("desired_frames", s.desired_frames);
  readPath(r, s.path);
}

void validate(const ServoSettings& s)
{
  s.feature.validate();
  s.control.validate();
  s.convergence.validate();
  s.limits.validate();
  requireRange("desired_frames", s.desired_frames, 1, 100);
  try
  {
    s.path.validate();
  }
  catch (const std::invalid_argument& e)
  {
    throw std::invalid_argument(std::string("path mode (keyframe_* / recording_speed / forward_speed): ") + e.what());
  }
}
}  // namespace

ServoSettings readSettings(const ParamSource& given, const std::string& config_dir)
{
  YamlParams own;
  own.load(featureFile(config_dir, given.text("feature")));
  ServoSettings s;
  readInto(Reader{FeatureLayer(given, own), false}, s);
  validate(s);
  return s;
}

void applyKeys(const ParamSource& p, ServoSettings& s)
{
  readInto(Reader{p, true}, s);
  validate(s);
}

void applyFeatureFile(const std::string& config_dir, ServoSettings& s)
{
  YamlParams own;
  own.load(featureFile(config_dir, s.feature.type));
  applyKeys(own, s);
}

YamlParams defaultParams(const std::string& config_dir)
{
  YamlParams p;
  for (const char* f : {"servo.yaml", "tuning/law.yaml", "tuning/features.yaml", "tuning/path.yaml"})
    p.load(config_dir + "/" + f);
  return p;
}

ServoSettings defaultSettings(const std::string& config_dir, const std::string& feature)
{
  YamlParams p = defaultParams(config_dir);
  if (!feature.empty())
    p.set("feature", feature);
  return readSettings(p, config_dir);
}

FeatureParams defaultFeature(const std::string& config_dir, const std::string& type)
{
  return defaultSettings(config_dir, type).feature;
}
}  // namespace hbvs
