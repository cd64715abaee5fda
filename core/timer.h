#pragma once
// Wall-clock timing for benchmarks (`caslayout bench ...`): a monotonic
// stopwatch and a "median of repeats" runner. Unit tests never time anything.
#include <algorithm>
#include <chrono>
#include <vector>

namespace caslayout {

class Stopwatch {
 public:
  Stopwatch() : t0_(std::chrono::steady_clock::now()) {}
  void reset() { t0_ = std::chrono::steady_clock::now(); }
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }

 private:
  std::chrono::steady_clock::time_point t0_;
};

// Median of a sample (the upper middle of an even count); 0 for an empty one.
inline double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct TimingResult {
  double median_s = 0, min_s = 0;
  int repeats = 0;
};

// Runs f `warmup` times untimed, then until `repeats` runs or `budget_s` seconds
// have passed (at least 3 runs), and returns the median and minimum.
template <typename F>
TimingResult time_median(F&& f, int warmup, int repeats, double budget_s) {
  for (int i = 0; i < warmup; ++i) f();
  std::vector<double> t;
  Stopwatch total;
  while (static_cast<int>(t.size()) < repeats && (t.size() < 3 || total.seconds() < budget_s)) {
    Stopwatch sw;
    f();
    t.push_back(sw.seconds());
  }
  std::sort(t.begin(), t.end());
  return {t[t.size() / 2], t.front(), static_cast<int>(t.size())};
}

}  // namespace caslayout
