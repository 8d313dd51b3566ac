#include "sweep_run.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <utility>

namespace axis_sim {
namespace {

struct Job {
  SimConfig cfg;
  Metrics result;
  std::string error;
};

}  // namespace

SweepRun run_sweep(const SimConfig& base, const std::vector<SweepCase>& cases, unsigned threads, bool progress) {
  const auto t0 = std::chrono::steady_clock::now();
  // Jobs: the exact references first (one per distinct step), then every non-exact case.
  std::vector<Job> jobs;
  std::vector<std::pair<double, int>> ref_keys;  // (step, drive delay)
  std::vector<std::size_t> ref_of(cases.size()), job_of(cases.size());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::pair<double, int> key{cases[i].step_m, cases[i].drive_delay_ticks};
    const auto it = std::find(ref_keys.begin(), ref_keys.end(), key);
    ref_of[i] = static_cast<std::size_t>(it - ref_keys.begin());
    if (it != ref_keys.end()) continue;
    ref_keys.push_back(key);
    SweepCase c = cases[i];
    c.compensator = "exact";
    jobs.push_back({case_config(base, c), {}, {}});
  }
  for (std::size_t i = 0; i < cases.size(); ++i) {
    if (cases[i].compensator == "exact") {
      job_of[i] = ref_of[i];
    } else {
      job_of[i] = jobs.size();
      jobs.push_back({case_config(base, cases[i]), {}, {}});
    }
  }

  std::atomic<std::size_t> next{0}, done{0};
  auto work = [&] {
    for (;;) {
      const std::size_t j = next.fetch_add(1);
      if (j >= jobs.size()) return;
      try {
        jobs[j].result = run_case(jobs[j].cfg);
      } catch (const std::exception& e) {
        jobs[j].error = e.what();
      }
      done.fetch_add(1);
    }
  };
  const unsigned n = std::max(1u, std::min(threads, static_cast<unsigned>(jobs.size())));
  std::vector<std::thread> pool;
  pool.reserve(n);
  for (unsigned k = 0; k < n; ++k) {
    try {
      pool.emplace_back(work);
    } catch (const std::system_error&) {
      break;  // fewer threads than asked: the ones running take the rest
    }
  }
  if (pool.empty()) work();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  if (progress) {
    for (;;) {
      const std::size_t d = done.load();
      std::fprintf(stderr, "\rsweep: %zu/%zu runs, %.1f s", d, jobs.size(), elapsed());
      if (d == jobs.size()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    std::fputc('\n', stderr);
  }
  for (auto& t : pool) t.join();

  for (const auto& j : jobs) {
    if (!j.error.empty()) throw std::invalid_argument(j.error);
  }
  SweepRun r;
  r.metrics.reserve(cases.size());
  r.exact.reserve(cases.size());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    r.metrics.push_back(jobs[job_of[i]].result);
    r.exact.push_back(jobs[ref_of[i]].result);
  }
  r.simulations = jobs.size();
  r.wall_time_s = elapsed();
  return r;
}

}  // namespace axis_sim
