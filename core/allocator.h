#pragma once
// Caching allocator for tensor storage. Freed blocks go back to a per-size-class
// free list and are reused; nothing is returned to the OS. A first touch of
// fresh memory costs ~10 µs per 4 KiB page (measured, docs/design/performance.md §1), so a
// training or sampling loop whose shapes repeat must map no fresh memory after
// its first iteration; pool_stats() lets tests and benchmarks prove that.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace caslayout {

struct PoolStats {
  uint64_t fresh_allocs = 0;   // blocks obtained from the system
  uint64_t fresh_bytes = 0;    // bytes obtained from the system (never given back)
  uint64_t reused_allocs = 0;  // blocks served from the free lists
  uint64_t live_bytes = 0;     // bytes handed out and not yet freed
  uint64_t peak_live_bytes = 0;
};

// Returns 64-byte aligned storage for at least n floats; *capacity receives the
// size class (floats) to pass back to pool_free.
float* pool_alloc(size_t n, size_t* capacity);
void pool_free(float* p, size_t capacity);
PoolStats pool_stats();
// Releases every cached (free) block to the system; live blocks are untouched.
void pool_trim();

// n floats of buf from its first 64-byte boundary (buf grows as needed, never
// shrinks): per-thread scratch whose alignment never depends on where malloc put it.
// Eigen splits a row into a scalar head, packets and a scalar tail by the address,
// and exp() and sum() round differently on the two paths, so scratch at a
// heap-dependent address made results depend on unrelated allocations (the sampled
// layouts changed with the length of the --out path).
float* aligned_floats(std::vector<float>& buf, size_t n);

}  // namespace caslayout
