#pragma once
// The one home of OpenMP in caslayout (STYLE B10): coarse-grained parallel loops,
// serial below a grain size so tiny ops never pay a fork/join (~3 µs here), and
// never nested (inside a parallel region the loop runs serially).
#include <omp.h>

#include <cstdint>

namespace caslayout {

// Threads parallel loops and GEMMs may use: the set_num_threads value, or 1
// inside a SerialRegion on this thread.
int num_threads();
void set_num_threads(int n);
// The set_num_threads value (or OpenMP's default), whether or not this thread is
// in a SerialRegion; and whether it is.
int configured_threads();
bool in_serial_region();

// While alive (and enabled), every parallel_for and gemm started on this thread
// runs serially. For work too small to amortise one fork/join per op, e.g. a
// batch-1 denoiser forward: ~45 parallel regions of a few µs of work each,
// where one descheduled worker on the shared machine stalls the whole op.
class SerialRegion {
 public:
  explicit SerialRegion(bool enable = true);
  ~SerialRegion();
  SerialRegion(const SerialRegion&) = delete;
  SerialRegion& operator=(const SerialRegion&) = delete;

 private:
  bool prev_;
};

// Calls f(begin, end) on contiguous, static chunks of [0, n), one per thread.
// Work below `grain` items (or any call from inside a parallel region) runs
// serially on the calling thread.
template <typename F>
void parallel_for(int64_t n, int64_t grain, F&& f) {
  if (n <= 0) return;
  int threads = num_threads();
  if (threads <= 1 || n < grain || omp_in_parallel()) {
    f(int64_t{0}, n);
    return;
  }
  int64_t chunks = n < threads ? n : threads;
#pragma omp parallel num_threads(static_cast<int>(chunks))
  {
    int64_t t = omp_get_thread_num();
    int64_t b = n * t / chunks, e = n * (t + 1) / chunks;
    if (b < e) f(b, e);
  }
}

}  // namespace caslayout
