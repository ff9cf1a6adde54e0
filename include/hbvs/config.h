// The configuration: one reader of the named parameters (the keys of config/servo.yaml,
// config/tuning/*.yaml and config/features/<feature>.yaml) for the node, the tools and the tests,
// so that every knob has one name everywhere. No ROS: the node hands its private namespace in
// through ParamSource. Tiers: docs/nodes.md.
#pragma once

#include "hbvs/control_law.h"
#include "hbvs/convergence.h"
#include "hbvs/feature.h"
#include "hbvs/path_follower.h"

#include <yaml-cpp/yaml.h>

#include <map>
#include <string>
#include <vector>

namespace hbvs
{
/// Named values. The getters throw std::invalid_argument naming the key (and where it is) when it is
/// missing or of another type.
class ParamSource
{
public:
  virtual ~ParamSource() = default;
  virtual bool has(const std::string& key) const = 0;
  virtual double number(const std::string& key) const = 0;
  virtual int integer(const std::string& key) const = 0;
  virtual bool flag(const std::string& key) const = 0;
  virtual std::string text(const std::string& key) const = 0;
};

/// YAML files layered in order (a later file's key replaces an earlier one's), and keys set one by one.
class YamlParams : public ParamSource
{
public:
  /// Reads the top-level keys of a YAML mapping; throws std::invalid_argument naming the file.
  void load(const std::string& file);
  /// Sets `key` from its text as YAML reads a scalar ("0.5", "true", "hog").
  void set(const std::string& key, const std::string& value);
  bool has(const std::string& key) const override;
  double number(const std::string& key) const override;
  int integer(const std::string& key) const override;
  bool flag(const std::string& key) const override;
  std::string text(const std::string& key) const override;
  std::vector<std::string> keys() const;

private:
  template <class T>
  T get(const std::string& key, const char* type) const;
  std::map<std::string, YAML::Node> values_;
  std::map<std::string, std::string> origin_;  // the file (or "set") each key came from
};

/// What the method reads of the configuration: a servo's feature, law, verdict, command limits and
/// path following.
struct ServoSettings
{
  FeatureParams feature;
  ControlParams control;
  ConvergenceParams convergence;
  CommandLimits limits;
  PathParams path;
  bool pioneer = false;    ///< robot: pioneer (only the yaw rate is servoed), else gantry
  int desired_frames = 8;  ///< a desired image taken from the camera is the mean of this many frames
};

/// The keys of a feature's measured defaults (config/features/<feature>.yaml holds each).
const std::vector<std::string>& featureKeys();
/// <config_dir>/features/<type>.yaml.
std::string featureFile(const std::string& config_dir, const std::string& type);

/// Reads and validates every key of the method from `p`; the keys of featureKeys() that `p` lacks
/// come from the feature's own file (featureFile, read from `config_dir`). Throws
/// std::invalid_argument naming a missing, mistyped or out-of-range key.
ServoSettings readSettings(const ParamSource& p, const std::string& config_dir);

/// Sets the fields of the keys that `p` has (any key readSettings reads; the others stay), then
/// validates `s`: the tools' overrides (hbvs_study --set KEY=VALUE). Throws std::invalid_argument.
void applyKeys(const ParamSource& p, ServoSettings& s);

/// Sets the keys of the feature's own file (featureFile of s.feature.type) in `s`: the feature's
/// measured defaults over whatever else `s` holds. Throws std::invalid_argument.
void applyFeatureFile(const std::string& config_dir, ServoSettings& s);

/// config/servo.yaml and config/tuning/{law,features,path}.yaml, in that order: the node's defaults.
YamlParams defaultParams(const std::string& config_dir);
/// readSettings of defaultParams, with `feature` as the feature when it is not empty: what the node
/// runs with by default, for the tools and the tests.
ServoSettings defaultSettings(const std::string& config_dir, const std::string& feature = "");
/// The parameters of feature `type` as the node runs it by default (defaultSettings(...).feature).
FeatureParams defaultFeature(const std::string& config_dir, const std::string& type);
}  // namespace hbvs
