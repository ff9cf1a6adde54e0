// Runs a tiny convergence study with the hbvs_study executable: CSV shape, zero noise converges
// for every method, the same seed gives the same CSV, and shards merge into the whole.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace
{
std::string run(const std::string& args)
{
  const std::string cmd = std::string(HBVS_STUDY_EXE) + " --no-progress " + args + " 2>&1";
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p)
    return "popen failed";
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0)
    out.append(buf, n);
  const int rc = pclose(p);
  if (rc != 0)
    out = "exit status " + std::to_string(rc) + ": " + out;
  return out;
}

std::vector<std::vector<std::string>> readCsv(const std::string& path)
{
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line))
  {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string x;
    while (std::getline(ss, x, ','))
      f.push_back(x);
    rows.push_back(f);
  }
  return rows;
}

const std::string kTiny = "--steps 2 --runs 3 --width 96 --height 72 --max-iterations 250 --blur 1.0 --threads 2 ";
}  // namespace

TEST(Study, TinyStudyShapeAndZeroNoiseConverges)
{
  const std::string dir = testing::TempDir();
  const std::string out = run(kTiny + "--seed 5 --csv " + dir + "/a.csv");
  ASSERT_NE(out.find("convergence [%]"), std::string::npos) << out;
  const auto rows = readCsv(dir + "/a.csv");
  ASSERT_EQ(rows.size(), 1u + 5 * 2 * 3) << "header + methods x steps x runs";
  ASSERT_EQ(rows[0].size(), 30u);
  EXPECT_EQ(rows[0][0], "method");
  EXPECT_EQ(rows[0][17], "witness_mm");
  EXPECT_EQ(rows[0][22], "regrids");
  EXPECT_EQ(rows[0][23], "entered");
  EXPECT_EQ(rows[0][24], "reversals");
  EXPECT_EQ(rows[0][26], "max_dw");
  EXPECT_EQ(rows[0][27], "verdict_at");
  EXPECT_EQ(rows[0][29], "verdict_rotation_deg");
  for (size_t k = 1; k < rows.size(); ++k)
  {
    ASSERT_EQ(rows[k].size(), 30u);
    if (rows[k][1] == "0")  // step 0: no noise at all, the start is the goal
    {
      EXPECT_EQ(rows[k][11], "1") << rows[k][0] << " run " << rows[k][2] << " did not converge from zero noise";
      EXPECT_EQ(rows[k][16], "converged") << rows[k][0] << " run " << rows[k][2] << ": the monitor disagrees";
      for (int c = 3; c < 9; ++c)
        EXPECT_EQ(std::stod(rows[k][c]), 0.0);
      EXPECT_EQ(rows[k][24], "0") << "at the goal from the start, the commands reverse";
      EXPECT_GT(std::stoi(rows[k][27]), 0) << "the verdict's frame is recorded";
    }
  }
  // Reproducible: the same seed, other thread count, same CSV (up to the timing column, 15).
  run(kTiny + "--seed 5 --threads 1 --csv " + dir + "/b.csv");
  const auto again = readCsv(dir + "/b.csv");
  ASSERT_EQ(again.size(), rows.size());
  for (size_t k = 0; k < rows.size(); ++k)
    for (size_t c = 0; c < rows[k].size(); ++c)
    {
      if (c != 15)
      {
        EXPECT_EQ(rows[k][c], again[k][c]) << "row " << k << " column " << c;
      }
    }
  // Another seed draws other starts.
  run(kTiny + "--seed 6 --csv " + dir + "/c.csv");
  EXPECT_NE(readCsv(dir + "/c.csv")[5][3], rows[5][3]);
  // Two shards merge into the whole study.
  run(kTiny + "--seed 5 --shard 0/2 --csv " + dir + "/s0.csv");
  run(kTiny + "--seed 5 --shard 1/2 --csv " + dir + "/s1.csv");
  const auto s0 = readCsv(dir + "/s0.csv"), s1 = readCsv(dir + "/s1.csv");
  EXPECT_EQ(s0.size() + s1.size(), rows.size() + 1);
  run("--merge " + dir + "/m.csv " + dir + "/s0.csv " + dir + "/s1.csv");
  const auto m = readCsv(dir + "/m.csv");
  ASSERT_EQ(m.size(), rows.size());
  for (size_t k = 1; k < m.size(); ++k)
    EXPECT_EQ(m[k][3], rows[k][3]);
}

TEST(Study, CommandLimitsBoundEveryRunsCommands)
{
  const std::string dir = testing::TempDir();
  run(kTiny + "--methods hs,intensity --accel 2,6 --ramp-time 0.3 --latency 1 --time-constant 0.05 --csv " + dir +
      "/limits.csv");
  const auto rows = readCsv(dir + "/limits.csv");
  ASSERT_EQ(rows.size(), 1u + 2 * 2 * 3);
  for (size_t k = 1; k < rows.size(); ++k)
  {
    // per frame (1/30 s) at most 2 / 30 m/s and 6 / 30 rad/s, but for the zero of a verdict (next to
    // nothing: within 1e-4) or of a fault (immediate by design, whatever the command was)
    if (rows[k][16] == "fault" || rows[k][16] == "diverged")
      continue;
    EXPECT_LE(std::stod(rows[k][25]), 2.0 / 30 + 1e-4) << "row " << k;
    EXPECT_LE(std::stod(rows[k][26]), 6.0 / 30 + 1e-4) << "row " << k;
    if (rows[k][1] == "0")
    {
      EXPECT_EQ(rows[k][11], "1") << "at the goal from the start, a late robot with limited commands stays there";
    }
  }
}

TEST(Study, ListsTheFeatureRegistry)
{
  const std::string out = run("--list-methods");
  for (const char* name : {"intensity", "hs_synth", "hs", "hog", "photometric"})
    EXPECT_NE(out.find(name), std::string::npos) << out;
}

TEST(Study, BadOptionsAreRefused)
{
  EXPECT_NE(run("--methods sift").find("unknown feature 'sift'"), std::string::npos);
  EXPECT_NE(run("--shard 3/2").find("--shard"), std::string::npos);
  EXPECT_NE(run("--frobnicate").find("unknown option"), std::string::npos);
  EXPECT_NE(run("--image-noise -1").find("--image-noise"), std::string::npos);
  EXPECT_NE(run("--tolerance 0,0.1").find("tolerance_linear"), std::string::npos);
  EXPECT_NE(run("--verdict-frames 1").find("window"), std::string::npos);
  EXPECT_NE(run("--renderer povray").find("renderer 'povray'"), std::string::npos);
  EXPECT_NE(run("--camera 500,500,100").find("--camera"), std::string::npos);
  EXPECT_NE(run("--near-linear -1").find("near_linear"), std::string::npos);
  EXPECT_NE(run("--robust cauchy").find("robust = cauchy"), std::string::npos);
  EXPECT_NE(run("--robust-engage 2").find("robust_engage"), std::string::npos);
  EXPECT_NE(run("--robust-release 1").find("robust_release"), std::string::npos);
  EXPECT_NE(run("--robust-release 0.01 --robust-engage 0.001").find("below robust_engage"), std::string::npos);
  EXPECT_NE(run("--occlusion 1.5").find("--occlusion"), std::string::npos);
  EXPECT_NE(run("--accel 0.5").find("--accel"), std::string::npos);
  EXPECT_NE(run("--interaction-depth median").find("constant,desired,current"), std::string::npos);
  EXPECT_NE(run("--depth-camera 0.003,1.5").find("depth holes"), std::string::npos);
  EXPECT_NE(run("--depth-camera 0.003").find("--depth-camera"), std::string::npos);
  EXPECT_NE(run("--accel -1,1").find("max_linear_acceleration"), std::string::npos);
  EXPECT_NE(run("--latency 99").find("latency_frames"), std::string::npos);
  EXPECT_NE(run("--time-constant -1").find("velocity_time_constant"), std::string::npos);
  EXPECT_NE(run("--occlusion 0.1 --occluder-texture /nonexistent.png").find("cannot read"), std::string::npos);
  EXPECT_NE(run("--set cell_overlap=0.7").find("cell_overlap"), std::string::npos);
  EXPECT_NE(run("--set gain").find("KEY=VALUE"), std::string::npos);
  EXPECT_NE(run("--set hold=maybe").find("hold"), std::string::npos);
  EXPECT_NE(run("--overlap -1").find("cell_overlap"), std::string::npos) << "no '-1: the feature's' any more";
}

// An option named after a configuration key is that key: --overlap F is --set cell_overlap=F, and
// both differ from the feature's own value (config/features/hog.yaml: 0.5).
TEST(Study, AnOptionIsItsConfigurationKey)
{
  const std::string base = kTiny + "--methods hog --steps 1 --runs 2 ";
  const std::string a = testing::TempDir() + "hbvs_study_key_a.csv", b = testing::TempDir() + "hbvs_study_key_b.csv",
                    c = testing::TempDir() + "hbvs_study_key_c.csv";
  run(base + "--sigma-xy 0.004 --overlap 0 --csv " + a);
  run(base + "--sigma-xy 0.004 --set cell_overlap=0 --csv " + b);
  run(base + "--sigma-xy 0.004 --csv " + c);
  auto withoutTime = [](std::vector<std::vector<std::string>> rows) {
    for (auto& r : rows)
      if (r.size() > 15)
        r.erase(r.begin() + 15);  // time_s
    return rows;
  };
  const auto ra = withoutTime(readCsv(a)), rb = withoutTime(readCsv(b)), rc = withoutTime(readCsv(c));
  ASSERT_EQ(ra.size(), 3u);
  EXPECT_EQ(ra, rb);
  EXPECT_NE(ra, rc) << "disjoint cells and hog's overlapping ones end the same runs differently";
}
