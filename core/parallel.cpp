#include "core/parallel.h"

namespace caslayout {

namespace {
int g_threads = 0;  // 0 = not set: use OpenMP's default
}

int num_threads() { return g_threads > 0 ? g_threads : omp_get_max_threads(); }
void set_num_threads(int n) {
  g_threads = n;
  if (n > 0) omp_set_num_threads(n);
}

}  // namespace caslayout
