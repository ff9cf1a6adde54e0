// hbvs_study's report: a CSV row per run, the merge of shards, and the summary.
#include "study.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace hbvs
{
namespace study
{
std::vector<std::string> split(const std::string& s, char c)
{
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, c))
    if (!item.empty())
      out.push_back(item);
  return out;
}

const char* const kHeader =
    "method,step,run,dx_m,dy_m,dz_m,rx_deg,ry_deg,rz_deg,illumination,visible_fraction,converged,iterations,"
    "final_translation_mm,final_rotation_deg,time_s,outcome,witness_mm,witness_deg,delta_mm,delta_deg,refines,regrids,entered,"
    "reversals,max_dv,max_dw,verdict_at,verdict_translation_mm,verdict_rotation_deg";
namespace
{
constexpr size_t kColumns = 30;
}  // namespace

std::string toCsv(const Result& r)
{
  char buf[512];
  std::snprintf(buf, sizeof(buf), "%s,%d,%d,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%.4f,%.3f,%d,%d,%.5f,%.5f,%.3f,%s,%.5g,%.5g,%.5g,%.5g,%d,%d,%d,%d,%.4g,%.4g,%d,%.5f,%.5f",
                r.method.c_str(), r.step, r.run, r.offset[0], r.offset[1], r.offset[2], r.offset[3], r.offset[4],
                r.offset[5], r.illumination, r.visible, r.converged ? 1 : 0, r.iterations, r.final_t, r.final_r,
                r.seconds, r.outcome.c_str(), r.witness_mm, r.witness_deg, r.delta_mm, r.delta_deg, r.refines, r.regrids, r.entered,
                r.reversals, r.max_dv, r.max_dw, r.verdict_at, r.verdict_t, r.verdict_r);
  return buf;
}

bool fromCsv(const std::string& line, Result& r)
{
  const std::vector<std::string> f = split(line, ',');
  if (f.size() != kColumns || f[0] == "method")
    return false;
  r.method = f[0];
  r.step = std::stoi(f[1]);
  r.run = std::stoi(f[2]);
  for (int k = 0; k < 6; ++k)
    r.offset[k] = std::stod(f[3 + k]);
  r.illumination = std::stod(f[9]);
  r.visible = std::stod(f[10]);
  r.converged = f[11] == "1";
  r.iterations = std::stoi(f[12]);
  r.final_t = std::stod(f[13]);
  r.final_r = std::stod(f[14]);
  r.seconds = std::stod(f[15]);
  r.outcome = f[16];
  r.witness_mm = std::stod(f[17]);
  r.witness_deg = std::stod(f[18]);
  r.delta_mm = std::stod(f[19]);
  r.delta_deg = std::stod(f[20]);
  r.refines = std::stoi(f[21]);
  r.regrids = std::stoi(f[22]);
  r.entered = std::stoi(f[23]);
  r.reversals = std::stoi(f[24]);
  r.max_dv = std::stod(f[25]);
  r.max_dw = std::stod(f[26]);
  r.verdict_at = std::stoi(f[27]);
  r.verdict_t = std::stod(f[28]);
  r.verdict_r = std::stod(f[29]);
  return true;
}

void summary(const std::vector<Result>& results, std::ostream& os)
{
  std::map<std::string, std::map<int, std::pair<int, int>>> table;  // method -> step -> (ok, n)
  int max_step = 0;
  for (const Result& r : results)
  {
    auto& c = table[r.method][r.step];
    c.first += r.converged;
    c.second += 1;
    max_step = std::max(max_step, r.step);
  }
  os << "convergence [%] per noise step\nmethod      ";
  for (int s = 0; s <= max_step; ++s)
    os << "  " << (s < 10 ? " " : "") << s << "  ";
  os << "\n";
  for (const auto& m : table)
  {
    char name[16];
    std::snprintf(name, sizeof(name), "%-12s", m.first.c_str());
    os << name;
    for (int s = 0; s <= max_step; ++s)
    {
      auto it = m.second.find(s);
      char cell[16];
      if (it == m.second.end())
        std::snprintf(cell, sizeof(cell), "   -  ");
      else
        std::snprintf(cell, sizeof(cell), " %4.0f ", 100.0 * it->second.first / it->second.second);
      os << cell;
    }
    os << "\n";
  }
  // Per method over all steps: speed and precision of the converged runs, and the verdict's honesty
  // against the ground truth at the end (within 1 mm / 0.1 deg: "at the goal").
  os << "method       converged  median_iterations  median_final_mm  median_final_deg  at_goal  called  "
        "recall  false_successes\n";
  for (const auto& m : table)
  {
    std::vector<double> it, ft, fr;
    int ok = 0, n = 0, at = 0, called = 0, hit = 0, false_ok = 0;
    for (const Result& r : results)
    {
      if (r.method != m.first)
        continue;
      ++n;
      const bool within = r.outcome != "diverged" && r.final_t <= 1.0 && r.final_r <= 0.1;
      const bool says = r.outcome == "converged" || (r.outcome == "at_goal" && r.delta_mm <= 1.0 && r.delta_deg <= 0.1);
      at += within;
      called += says;
      hit += within && says;
      false_ok += (says && !within) ||
                  (r.outcome == "at_goal" && (r.final_t > std::max(1.0, r.delta_mm) || r.final_r > std::max(0.1, r.delta_deg)));
      if (!r.converged)
        continue;
      ++ok;
      it.push_back(r.iterations);
      ft.push_back(r.final_t);
      fr.push_back(r.final_r);
    }
    auto median = [](std::vector<double> v) {
      if (v.empty())
        return std::nan("");
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    char line[240];
    std::snprintf(line, sizeof(line), "%-12s %5.1f %%  %17.0f  %15.4f  %16.4f  %7d  %6d  %5.1f%%  %15d\n", m.first.c_str(),
                  100.0 * ok / std::max(n, 1), median(it), median(ft), median(fr), at, called,
                  at > 0 ? 100.0 * hit / at : 100.0, false_ok);
    os << line;
  }
  // The confusion matrix: the verdict at the end against the ground truth.
  os << "verdict vs ground truth (at the goal: within 1 mm / 0.1 deg at the end)\n"
        "method       verdict     at_goal  elsewhere\n";
  const char* verdicts[] = {"converged", "at_goal", "stalled", "left_goal", "running", "fault", "diverged"};
  for (const auto& m : table)
    for (const char* v : verdicts)
    {
      int in = 0, out = 0;
      for (const Result& r : results)
        if (r.method == m.first && r.outcome == v)
        {
          const bool within = r.outcome != std::string("diverged") && r.final_t <= 1.0 && r.final_r <= 0.1;
          in += within;
          out += !within;
        }
      if (in + out == 0)
        continue;
      char line[120];
      std::snprintf(line, sizeof(line), "%-12s %-10s %8d %10d\n", m.first.c_str(), v, in, out);
      os << line;
    }
}

void sortResults(std::vector<Result>& v)
{
  std::sort(v.begin(), v.end(), [](const Result& a, const Result& b) {
    return std::tie(a.method, a.step, a.run) < std::tie(b.method, b.step, b.run);
  });
}

int merge(int argc, char** argv, int i)
{
  if (i + 2 >= argc + 1 || i + 1 >= argc)
    throw std::invalid_argument("--merge needs OUT and at least one IN file");
  const std::string out = argv[i + 1];
  std::vector<Result> all;
  for (int k = i + 2; k < argc; ++k)
  {
    std::ifstream in(argv[k]);
    if (!in)
      throw std::invalid_argument(std::string("cannot read ") + argv[k]);
    std::string line;
    while (std::getline(in, line))
    {
      Result r;
      if (fromCsv(line, r))
        all.push_back(r);
    }
  }
  sortResults(all);
  std::ofstream os(out);
  os << kHeader << "\n";
  for (const Result& r : all)
    os << toCsv(r) << "\n";
  summary(all, std::cout);
  return 0;
}
}  // namespace study
}  // namespace hbvs
