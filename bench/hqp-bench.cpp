// `make bench`: every case of bench-cases.hpp with every solver as a Google
// Benchmark (one iteration = one solve or control tick, timed manually so
// the median and p99 come out as counters), then the summary table with
// each solver's ratio to native.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>

#include "bench-cases.hpp"

using namespace hqp::bench;

namespace {
std::vector<Result> results;
}

int main(int argc, char** argv) {
  for (const auto& c : allCases())
    for (const auto& s : benchSolvers()) {
      if (!c.accepts(s)) continue;
      benchmark::RegisterBenchmark(
          (c.name + "/" + s).c_str(),
          [c, s](benchmark::State& state) {
            Runner r = c.make(s);
            std::vector<double> us;
            int notOptimal = 0;
            for (auto _ : state) {
              if (r.prepare) r.prepare();
              const auto t0 = std::chrono::steady_clock::now();
              notOptimal += !r.tick();
              const double dt =
                  std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
              us.push_back(dt);
              state.SetIterationTime(dt * 1e-6);
            }
            const double med = percentile(us, 0.5), p99 = percentile(us, 0.99);
            state.counters["median_us"] = med;
            state.counters["p99_us"] = p99;
            state.counters["not_optimal"] = notOptimal;
            results.push_back({c.name, s, med, p99, static_cast<int>(us.size()), notOptimal});
          })
          ->UseManualTime()
          ->Iterations(c.ticks)
          ->Unit(benchmark::kMicrosecond);
    }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::printf("\n%s", table(results).c_str());
  return 0;
}
