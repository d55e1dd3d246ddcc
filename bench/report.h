// bench/report.h: what every benchmark's report needs: Google Benchmark's
// mean times kept as they are printed, number formatting for the Markdown
// tables, and the machine facts (CPU, load average) the tables record.
// Plain functions; RecordingReporter is used from the bench's main thread.
#pragma once

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace pb::bench {

// Google Benchmark's mean times of one benchmark, nanoseconds, and its
// items_per_second counter (0 when it sets none).
struct GbenchTimes {
  double real_ns = 0.0;
  double cpu_ns = 0.0;
  double items_per_s = 0.0;
};

// Forwards to the console and keeps each benchmark's mean times, by name.
class RecordingReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      double to_ns = 1.0;
      switch (run.time_unit) {
        case benchmark::kNanosecond: break;
        case benchmark::kMicrosecond: to_ns = 1e3; break;
        case benchmark::kMillisecond: to_ns = 1e6; break;
        case benchmark::kSecond: to_ns = 1e9; break;
      }
      GbenchTimes t{run.GetAdjustedRealTime() * to_ns, run.GetAdjustedCPUTime() * to_ns, 0.0};
      if (const auto it = run.counters.find("items_per_second"); it != run.counters.end()) {
        t.items_per_s = it->second.value;
      }
      times[run.benchmark_name()] = t;
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, GbenchTimes> times;
};

// `value` with `digits` decimals.
inline std::string Fixed(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, value);
  return buffer;
}

// 1234567 -> "1,234,567", for any integer type.
template <typename Int>
  requires std::is_integral_v<Int>
std::string WithThousands(Int n) {
  const std::string all = std::to_string(n);
  const size_t sign = all.front() == '-' ? 1 : 0;
  const std::string_view digits = std::string_view(all).substr(sign);
  std::string out(all.substr(0, sign));
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i != 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

// A rate per second, rounded, with thousands separators.
inline std::string Rate(double per_s) {
  return WithThousands(static_cast<uint64_t>(std::llround(per_s)));
}

// The first line of `path` that starts with `key`, after its "key: "; the
// whole first line for an empty key; "unknown" when there is none.
inline std::string FirstLine(const char* path, std::string_view key) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (key.empty() || line.rfind(key, 0) == 0) {
      const size_t colon = line.find(':');
      return key.empty() || colon == std::string::npos ? line : line.substr(colon + 2);
    }
  }
  return "unknown";
}

// "0.52 / 0.58 / 0.59": the 1, 5 and 15 minute load averages.
inline std::string LoadAverage() {
  std::string line = FirstLine("/proc/loadavg", "");
  std::istringstream in(line);
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " / " + b + " / " + c;
}

// The benches' last step: `write` the Markdown to stdout when `path` is
// empty, else to the file at `path`. Returns main()'s exit code: 1, after
// "<bench>: cannot write <path>" on stderr, when the file cannot be written.
inline int WriteMarkdownTo(const std::string& path, const char* bench,
                           const std::function<void(std::ostream&)>& write) {
  if (path.empty()) {
    write(std::cout);
    return 0;
  }
  std::ofstream out(path);
  write(out);
  if (!out) {
    std::cerr << bench << ": cannot write " << path << "\n";
    return 1;
  }
  return 0;
}

}  // namespace pb::bench
