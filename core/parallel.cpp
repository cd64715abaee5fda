#include "core/parallel.h"

namespace caslayout {

namespace {
int g_threads = 0;  // 0 = not set: use OpenMP's default
thread_local bool t_serial = false;
}  // namespace

int num_threads() {
  if (t_serial) return 1;
  return configured_threads();
}
int configured_threads() { return g_threads > 0 ? g_threads : omp_get_max_threads(); }
bool in_serial_region() { return t_serial; }
void set_num_threads(int n) {
  g_threads = n;
  if (n > 0) omp_set_num_threads(n);
}

SerialRegion::SerialRegion(bool enable) : prev_(t_serial) { t_serial = prev_ || enable; }
SerialRegion::~SerialRegion() { t_serial = prev_; }

}  // namespace caslayout
