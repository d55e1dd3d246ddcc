// bench/stats.h: order statistics of measured times.
//
// Percentiles use the nearest rank on the sorted sample: the p-th
// percentile of n values is the ceil(p/100 * n)-th smallest, so the p99 of
// 10,000 solves is the 9,900th fastest. Plain functions of their input.
#pragma once

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <vector>

namespace pb::bench {

struct TimeSummary {
  double median_s = 0.0;
  double p99_s = 0.0;
  double total_s = 0.0;
};

// The nearest-rank `percent` percentile of `sorted` (ascending, non-empty).
inline double Percentile(const std::vector<double>& sorted, double percent) {
  assert(!sorted.empty());
  const double rank = std::ceil(percent / 100.0 * static_cast<double>(sorted.size()));
  const auto index = static_cast<size_t>(std::max(1.0, rank)) - 1;
  return sorted[std::min(index, sorted.size() - 1)];
}

inline TimeSummary Summarize(std::vector<double> times_s) {
  TimeSummary s;
  if (times_s.empty()) return s;
  std::sort(times_s.begin(), times_s.end());
  s.median_s = Percentile(times_s, 50.0);
  s.p99_s = Percentile(times_s, 99.0);
  for (const double t : times_s) s.total_s += t;
  return s;
}

}  // namespace pb::bench
