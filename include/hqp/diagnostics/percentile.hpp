#pragma once
// The p-quantile of a sample, as the summaries, benchmarks and stress runs
// report it: the nearest rank (no interpolation); 0 for an empty sample.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace hqp::diagnostics {

/// p in [0, 1]: 0.5 the median, 0.99 the p99, 1 the maximum.
inline double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))];
}

}  // namespace hqp::diagnostics
