// The batch-1 helper thread (core/pair_thread.h) and the GEMM column split that
// uses it (core/ops/gemm_parallel.cpp, GemmSplit::pair): the split gives the
// same bits as the serial product at every kernel level, and a helper that is
// absent, or already taken by another thread, never stalls the caller.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <cstring>
#include <thread>
#include <vector>

#include "core/ops/attention.h"
#include "core/ops/gemm_kernels.h"
#include "core/ops/matmul.h"
#include "core/pair_thread.h"
#include "core/parallel.h"
#include "core/rng.h"
#include "tests/core/op_test_util.h"

using namespace caslayout;
using namespace caslayout::test;
namespace gk = caslayout::gemm_kernels;

namespace {

// Restores the thread count, the pair switch and the kernel level at the end.
struct PairScope {
  int threads = num_threads();
  bool enabled = pair_enabled();
  gk::Level level = gk::level();
  PairScope() { set_num_threads(2); }
  ~PairScope() {
    pause_pair_helper_for_testing(false);
    set_pair_enabled(enabled);
    gk::set_level(level);
    set_num_threads(threads);
  }
};

std::vector<float> random_floats(size_t n, uint64_t seed) {
  Rng rng(seed);
  std::vector<float> v(n);
  for (auto& x : v) x = rng.uniform() * 2.f - 1.f;
  return v;
}

}  // namespace

TEST_CASE("pair split of a GEMM in a SerialRegion: the serial product's bits at every kernel level", "[core]") {
  PairScope scope;
  SerialRegion serial;
  const int64_t ms[] = {1, 3, 8, 9, 17, 32, 33, 130};
  const int64_t ns[] = {64, 65, 128, 200, 384, 515};
  const int64_t ks[] = {16, 129, 512};
  for (gk::Level l : {gk::Level::avx512, gk::Level::avx2}) {
    if (!gk::cpu_supports(l)) continue;
    gk::set_level(l);
    int v = 0;
    for (int64_t M : ms)
      for (int64_t N : ns)
        for (int64_t K : ks) {
          const int f = v % 4;
          const bool ta = (f & 1) != 0, tb = (f & 2) != 0 || v % 3 == 0;  // x·Wᵀ (the linear) most often
          const float beta = v % 5 == 0 ? 1.f : 0.f;
          const bool with_bias = v % 2 == 0;
          ++v;
          const int64_t lda = (ta ? M : K) + 1, ldb = (tb ? K : N) + 3, ldc = N + 2;
          const auto A = random_floats(static_cast<size_t>((ta ? K : M) * lda), 1 + v);
          const auto B = random_floats(static_cast<size_t>((tb ? N : K) * ldb), 2 + v);
          const auto bias = random_floats(static_cast<size_t>(N), 3 + v);
          const auto C0 = random_floats(static_cast<size_t>(M * ldc), 4 + v);
          auto run = [&](bool pair) {
            set_pair_enabled(pair);
            std::vector<float> C = C0;
            gemm_bias(ta, tb, M, N, K, 0.75f, A.data(), lda, B.data(), ldb, beta, C.data(), ldc,
                      with_bias ? bias.data() : nullptr, true);
            return C;
          };
          set_pair_enabled(true);
          const bool split = gemm_split(M, N, K, num_threads()) == GemmSplit::pair;
          REQUIRE(split == (2.0 * M * N * K >= 3.0e4 && N >= 2 * gk::tile_cols()));
          const std::vector<float> with = run(true), without = run(false);
          INFO(gk::level_name(l) << " M=" << M << " N=" << N << " K=" << K << " ta=" << ta << " tb=" << tb);
          REQUIRE(std::memcmp(with.data(), without.data(), with.size() * sizeof(float)) == 0);
        }
  }
  set_pair_enabled(false);
  REQUIRE(!pair_available());
  REQUIRE(gemm_split(8, 512, 128, 1) == GemmSplit::serial);
}

TEST_CASE("pair split: only on one thread inside a SerialRegion with two threads configured", "[core]") {
  PairScope scope;
  set_pair_enabled(true);
  REQUIRE(!pair_available());  // not in a SerialRegion: OpenMP splits
  {
    SerialRegion serial;
    REQUIRE(pair_available());
    set_num_threads(1);
    REQUIRE(!pair_available());  // --threads 1: no second core to use
    set_num_threads(2);
    bool inside = true;
#pragma omp parallel num_threads(2)
    {
      if (!pair_available()) {
#pragma omp atomic write
        inside = false;
      }
    }
    // Inside the region a thread's own SerialRegion flag is unset (workers) or
    // omp_in_parallel() is true (the master): never a split.
    REQUIRE(!inside);
  }
}

TEST_CASE("run_pair: an absent helper or a second caller runs both halves on the calling thread", "[core]") {
  PairScope scope;
  set_pair_enabled(true);
  SerialRegion serial;
  // Warm the helper up once, so the cases below do not depend on its start.
  std::atomic<int> ran{0};
  auto count = [&](int) { ran.fetch_add(1); };
  run_pair(count);
  REQUIRE(ran.load() == 2);

  SECTION("a paused helper: the caller runs half 1 after half 0") {
    pause_pair_helper_for_testing(true);
    const auto me = std::this_thread::get_id();
    std::thread::id where[2];
    const uint64_t helper_before = pair_helper_halves();
    for (int i = 0; i < 50; ++i) {
      auto half = [&](int which) { where[which] = std::this_thread::get_id(); };
      run_pair(half);
      REQUIRE(where[0] == me);
      REQUIRE(where[1] == me);
    }
    REQUIRE(pair_helper_halves() == helper_before);
  }

  SECTION("a second thread, while the first one's task is out, does not wait for it") {
    std::atomic<bool> second_done{false}, timed_out{false};
    std::thread::id second_where[2];
    // Thread A's half 0 waits (at most 10 s) until thread B has finished its own
    // run_pair, which must therefore not wait for A's task or for the helper.
    auto a_half = [&](int which) {
      if (which != 0) return;
      const auto t0 = std::chrono::steady_clock::now();
      while (!second_done.load()) {
        if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(10)) {
          timed_out = true;
          return;
        }
        std::this_thread::yield();
      }
    };
    std::thread b([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));  // A has posted by now (or soon)
      auto b_half = [&](int which) { second_where[which] = std::this_thread::get_id(); };
      run_pair(b_half);
      second_done = true;
    });
    const auto b_id = b.get_id();
    run_pair(a_half);
    b.join();
    REQUIRE(!timed_out.load());
    // B ran both halves itself whenever A held the helper; if B came first, the
    // helper may have taken B's half 1, but never A's thread.
    REQUIRE(second_where[0] == b_id);
    REQUIRE(second_where[1] != std::this_thread::get_id());
  }
}

TEST_CASE("pair split of attention's (b, h) pairs in a SerialRegion: the same bits as without", "[core]") {
  PairScope scope;
  SerialRegion serial;
  for (int64_t nk : {1, 9, 64}) {
    const Var q = rv({1, 9, 128}, 11), k = rv({1, nk, 128}, 12), v = rv({1, nk, 128}, 13);
    Tensor key_mask({1, nk});
    for (int64_t j = 0; j < nk; ++j) key_mask[j] = j % 3 == 2 ? 0.f : 1.f;
    for (const Tensor& km : {Tensor(), key_mask}) {
      set_pair_enabled(true);
      const Tensor with = attention(q, k, v, 8, km).value();
      set_pair_enabled(false);
      const Tensor without = attention(q, k, v, 8, km).value();
      INFO("nk=" << nk << " mask=" << km.defined());
      REQUIRE(std::memcmp(with.data(), without.data(), static_cast<size_t>(with.numel()) * sizeof(float)) == 0);
    }
  }
}
