#include "core/allocator.h"

#include <cstdint>
#include <cstdlib>
#include <mutex>
#include <new>
#include <unordered_map>
#include <vector>

namespace caslayout {

namespace {

// Size classes: 16 floats minimum, then 8 classes per power of two (≤ 12.5 %
// waste), so the repeated shapes of a training step map onto the same classes.
size_t size_class(size_t n) {
  if (n <= 16) return 16;
  size_t p = 1;
  while (p < n) p <<= 1;     // smallest power of two ≥ n
  size_t step = (p >> 1) / 8;  // 8 classes between p/2 and p
  if (step == 0) return p;
  return ((n + step - 1) / step) * step;
}

struct Pool {
  std::mutex mu;
  std::unordered_map<size_t, std::vector<float*>> free_lists;
  PoolStats stats;
};

Pool& pool() {
  static Pool* p = new Pool();  // never destroyed: tensors may outlive static destruction
  return *p;
}

}  // namespace

float* pool_alloc(size_t n, size_t* capacity) {
  size_t cls = size_class(n);
  *capacity = cls;
  Pool& pl = pool();
  {
    std::lock_guard<std::mutex> lock(pl.mu);
    auto it = pl.free_lists.find(cls);
    if (it != pl.free_lists.end() && !it->second.empty()) {
      float* p = it->second.back();
      it->second.pop_back();
      pl.stats.reused_allocs++;
      pl.stats.live_bytes += cls * sizeof(float);
      if (pl.stats.live_bytes > pl.stats.peak_live_bytes) pl.stats.peak_live_bytes = pl.stats.live_bytes;
      return p;
    }
  }
  void* p = std::aligned_alloc(64, ((cls * sizeof(float) + 63) / 64) * 64);
  if (!p) throw std::bad_alloc();
  std::lock_guard<std::mutex> lock(pl.mu);
  pl.stats.fresh_allocs++;
  pl.stats.fresh_bytes += cls * sizeof(float);
  pl.stats.live_bytes += cls * sizeof(float);
  if (pl.stats.live_bytes > pl.stats.peak_live_bytes) pl.stats.peak_live_bytes = pl.stats.live_bytes;
  return static_cast<float*>(p);
}

void pool_free(float* p, size_t capacity) {
  if (!p) return;
  Pool& pl = pool();
  std::lock_guard<std::mutex> lock(pl.mu);
  pl.free_lists[capacity].push_back(p);
  pl.stats.live_bytes -= capacity * sizeof(float);
}

float* aligned_floats(std::vector<float>& buf, size_t n) {
  if (buf.size() < n + 16) buf.resize(n + 16);
  const auto p = reinterpret_cast<uintptr_t>(buf.data());
  return reinterpret_cast<float*>((p + 63) & ~uintptr_t{63});
}

PoolStats pool_stats() {
  Pool& pl = pool();
  std::lock_guard<std::mutex> lock(pl.mu);
  return pl.stats;
}

void pool_trim() {
  Pool& pl = pool();
  std::lock_guard<std::mutex> lock(pl.mu);
  for (auto& [cls, list] : pl.free_lists) {
    for (float* p : list) {
      std::free(p);
      pl.stats.fresh_bytes -= cls * sizeof(float);
    }
    list.clear();
  }
}

}  // namespace caslayout
