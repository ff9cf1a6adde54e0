// hbvs_study: convergence-area study of the paper's section V-B (Fig. 5), in process (core +
// renderer, no roscore). For each method and each of `steps` noise levels, `runs` initial poses
// are drawn around the desired pose and servoed; a run converges when its final ground-truth pose
// error is under the thresholds. Seeded: a run's initial pose depends only on (seed, step, run),
// so threads and shards never change the result. Its parts: study/options.cpp (the options),
// study/run.cpp (the protocol, one run), study/report.cpp (CSV, summary, merge).
//
//   hbvs_study [options] > summary.txt          (CSV with --csv FILE)
//   hbvs_study --merge out.csv shard0.csv shard1.csv ...
// Run with --help for the options.
#include "study/study.h"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <mutex>
#include <stdexcept>
#include <thread>

using namespace hbvs;
using namespace hbvs::study;

int main(int argc, char** argv)
{
  try
  {
    Options o;
    const int exit_status = parseOptions(argc, argv, o);
    if (exit_status >= 0)
      return exit_status;
    prepare(o);
    const Scene scene = studyScene(o);
    const CameraIntrinsics cam = studyCamera(o);
    std::vector<Job> jobs;
    int index = 0;
    for (int m = 0; m < static_cast<int>(o.methods.size()); ++m)
      for (int s = 0; s < o.steps; ++s)
        for (int r = 0; r < o.runs; ++r, ++index)
          if (index % o.shards == o.shard)
            jobs.push_back({m, s, r});
    std::vector<Result> results(jobs.size());
    std::atomic<size_t> next_job{0}, done{0};
    const int nthreads = o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
    cv::setNumThreads(1);
    const auto t0 = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
    std::mutex io;
    std::vector<std::thread> pool;
    for (int t = 0; t < nthreads; ++t)
      pool.emplace_back([&] {
        for (size_t k; (k = next_job++) < jobs.size();)
        {
          results[k] = runOne(o, scene, cam, jobs[k]);
          const size_t n = ++done;
          if (!o.progress)
            continue;
          std::lock_guard<std::mutex> lock(io);
          const int bar = static_cast<int>(40.0 * n / jobs.size());
          std::fprintf(stderr, "\r[%s%s] %zu/%zu  %.0f s elapsed, ETA %.0f s ", std::string(bar, '#').c_str(),
                       std::string(40 - bar, '.').c_str(), n, jobs.size(), elapsed(), elapsed() / n * (jobs.size() - n));
        }
      });
    for (auto& t : pool)
      t.join();
    if (o.progress)
      std::fprintf(stderr, "\n");
    sortResults(results);
    if (!o.csv.empty())
    {
      std::ofstream os(o.csv);
      if (!os)
        throw std::invalid_argument("cannot write " + o.csv);
      os << kHeader << "\n";
      for (const Result& r : results)
        os << toCsv(r) << "\n";
    }
    std::cout << (o.illumination ? "mode: spatial noise + decreasing illumination\n" : "mode: spatial noise\n");
    summary(results, std::cout);
    std::printf("%zu runs in %.1f s on %d thread(s)\n", results.size(), elapsed(), nthreads);
    return 0;
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "hbvs_study: %s\n", e.what());
    return 2;
  }
}
