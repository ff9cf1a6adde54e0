// The configuration's one reader (config.h): the tiers layered, each feature's own file, and the
// messages a bad key gets.
#include "hbvs/config.h"
#include "test_helpers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

using namespace hbvs;

namespace
{
/// `f` throws std::invalid_argument whose message contains every one of `parts`.
template <class F>
void expectMessage(F f, std::initializer_list<const char*> parts)
{
  try
  {
    f();
    ADD_FAILURE() << "no exception";
  }
  catch (const std::invalid_argument& e)
  {
    for (const char* p : parts)
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what() << " lacks " << p;
  }
}
}  // namespace

// The node's defaults: every feature reads its own file, and its measured values reach the structs.
TEST(Config, EachFeatureTakesItsOwnFile)
{
  const std::string dir = hbvs_test::configDir();
  for (const std::string& t : featureNames())
  {
    const ServoSettings s = defaultSettings(dir, t);
    EXPECT_EQ(s.feature.type, t);
    YamlParams own;
    own.load(featureFile(dir, t));
    for (const std::string& k : featureKeys())
      EXPECT_TRUE(own.has(k)) << t << " lacks " << k;
    EXPECT_EQ(own.keys().size(), featureKeys().size()) << t << ": a key the reader does not know";
    EXPECT_DOUBLE_EQ(s.feature.cell_overlap, own.number("cell_overlap")) << t;
    EXPECT_EQ(s.feature.robust, own.text("robust")) << t;
    EXPECT_EQ(s.feature.refine_rows, own.integer("refine_rows")) << t;
    EXPECT_DOUBLE_EQ(s.control.trust_angular, own.number("trust_angular")) << t;
  }
  const ServoSettings hog = defaultSettings(dir, "hog");
  EXPECT_EQ(hog.feature.robust, "huber");
  EXPECT_DOUBLE_EQ(hog.feature.robust_release, 0.01);
  EXPECT_DOUBLE_EQ(hog.feature.effectiveBlur(), hog.feature.blur_sigma * 4.0 / 3.0);
  EXPECT_DOUBLE_EQ(defaultSettings(dir, "hs_synth").feature.cell_overlap, 0.25);
  EXPECT_NEAR(defaultSettings(dir, "hs").control.trust_angular, 30.0 * M_PI / 180.0, 1e-15);
  // config/servo.yaml's own values
  const ServoSettings d = defaultSettings(dir);
  EXPECT_EQ(d.feature.type, "intensity");
  EXPECT_DOUBLE_EQ(d.control.lambda, 5.0);
  EXPECT_DOUBLE_EQ(d.feature.blur_sigma, 6.0);
  EXPECT_FALSE(d.pioneer);
}

// A key given (a node parameter, hbvs_study --set) wins over the feature's file; the rest of the file
// stays; applyKeys sets only what it is given.
TEST(Config, AKeyGivenWinsOverTheFeaturesFile)
{
  const std::string dir = hbvs_test::configDir();
  YamlParams p = defaultParams(dir);
  p.set("feature", "hog");
  p.set("cell_overlap", "0.25");
  p.set("robust", "tukey");
  const ServoSettings s = readSettings(p, dir);
  EXPECT_DOUBLE_EQ(s.feature.cell_overlap, 0.25);
  EXPECT_EQ(s.feature.robust, "tukey");
  EXPECT_DOUBLE_EQ(s.feature.robust_release, 0.01) << "hog's file for the key not given";
  ServoSettings t = s;
  YamlParams q;
  q.set("gain", "3");
  q.set("robot", "pioneer");
  applyKeys(q, t);
  EXPECT_DOUBLE_EQ(t.control.lambda, 3.0);
  EXPECT_TRUE(t.pioneer);
  EXPECT_FALSE(t.control.dof_mask[0]);
  EXPECT_TRUE(t.control.dof_mask[4]) << "a unicycle: the yaw rate only";
  EXPECT_DOUBLE_EQ(t.feature.cell_overlap, 0.25) << "a key not given stays";
  q.set("law", "paper");
  applyKeys(q, t);
  EXPECT_DOUBLE_EQ(t.feature.cell_overlap, 0.0) << "the paper's disjoint cells";
  EXPECT_EQ(t.feature.robust, "none");
}

// A missing key, a mistyped one, an out-of-range one and the old "-1: the feature's" are refused by
// name; an unknown feature names the valid ones.
TEST(Config, ABadKeyIsNamed)
{
  const std::string dir = hbvs_test::configDir();
  YamlParams p = defaultParams(dir);
  p.set("gain", "fast");
  expectMessage([&] { readSettings(p, dir); }, {"gain", "not a number"});
  p = defaultParams(dir);
  p.set("cell_overlap", "-1");
  expectMessage([&] { readSettings(p, dir); }, {"cell_overlap"});
  p = defaultParams(dir);
  p.set("robust", "auto");
  expectMessage([&] { readSettings(p, dir); }, {"auto", "none"});
  p = defaultParams(dir);
  p.set("feature", "sift");
  expectMessage([&] { readSettings(p, dir); }, {"sift", "valid are"});
  p = defaultParams(dir);
  p.set("damping", "sometimes");
  expectMessage([&] { readSettings(p, dir); }, {"damping", "adaptive"});
  YamlParams empty;
  empty.set("feature", "hs");
  expectMessage([&] { readSettings(empty, dir); }, {"missing", "config/servo.yaml"});
  expectMessage([&] { readSettings(defaultParams(dir), "/nonexistent"); }, {"/nonexistent/features/intensity.yaml"});
  YamlParams y;
  expectMessage([&] { y.load("/nonexistent/servo.yaml"); }, {"/nonexistent/servo.yaml"});
  const std::string list = testing::TempDir() + "hbvs_config_list.yaml";
  std::ofstream(list) << "- a\n- b\n";
  expectMessage([&] { y.load(list); }, {list.c_str(), "mapping"});
}
