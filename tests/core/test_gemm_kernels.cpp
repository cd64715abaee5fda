// The GEMM kernels at every level this CPU can run (core/ops/gemm_kernels.h):
// values against a plain triple loop on a sampled grid of M, N, K from 1 to 129
// around the register-tile edges of both levels, all transpose combinations,
// padded leading dimensions, α/β (β = 0 over NaN garbage), with and without
// bias, the K / column / row blocking of larger products, and the small-M x·Wᵀ
// kernels on their own.
#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/ops/gemm_kernels.h"
#include "core/ops/matmul.h"
#include "core/parallel.h"
#include "core/rng.h"
#include "tests/core/gemm_test_util.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

using namespace caslayout;
using namespace caslayout::test;
namespace gk = caslayout::gemm_kernels;

namespace {

// Every level this CPU runs, the widest first; restores the level in use at the end.
struct EachLevel {
  gk::Level saved = gk::level();
  std::vector<gk::Level> levels;
  explicit EachLevel(bool with_generic) {
    for (gk::Level l : {gk::Level::avx512, gk::Level::avx2, gk::Level::generic})
      if (gk::cpu_supports(l) && (with_generic || l != gk::Level::generic)) levels.push_back(l);
  }
  ~EachLevel() { gk::set_level(saved); }
};

void serial_gemm(const GemmCase& c, const float* A, int64_t lda, const float* B, int64_t ldb, float* C, int64_t ldc,
                 const float* bias) {
  gemm_bias(c.ta, c.tb, c.M, c.N, c.K, c.alpha, A, lda, B, ldb, c.beta, C, ldc, bias, false);
}

void threaded_gemm(const GemmCase& c, const float* A, int64_t lda, const float* B, int64_t ldb, float* C,
                   int64_t ldc, const float* bias) {
  gemm_bias(c.ta, c.tb, c.M, c.N, c.K, c.alpha, A, lda, B, ldb, c.beta, C, ldc, bias, true);
}

float alpha_of(int v) { return v % 3 == 0 ? 1.f : (v % 3 == 1 ? 0.75f : -1.5f); }
float beta_of(int v) { return v % 4 == 0 ? 0.f : (v % 4 == 1 ? 1.f : (v % 4 == 2 ? 0.f : -0.5f)); }

const int64_t kEdges[] = {1, 7, 8, 9, 15, 16, 17, 31, 32, 33, 63, 64, 65, 127, 128, 129};

}  // namespace

TEST_CASE("gemm kernels: the level in use is one the CPU supports, and others are refused", "[core]") {
  REQUIRE(gk::cpu_supports(gk::level()));
  REQUIRE(gk::cpu_supports(gk::Level::generic));
  REQUIRE(std::string(gk::level_name(gk::Level::avx2)) == "avx2");
  REQUIRE(gk::available() == (gk::level() != gk::Level::generic));
  EachLevel each(true);
  for (gk::Level l : {gk::Level::avx512, gk::Level::avx2})
    if (!gk::cpu_supports(l)) REQUIRE_THROWS_AS(gk::set_level(l), InternalError);
  for (gk::Level l : each.levels) {
    gk::set_level(l);
    REQUIRE(gk::level() == l);
  }
}

TEST_CASE("gemm at every kernel level equals a triple loop on a grid of M, N, K in 1..129", "[core]") {
  EachLevel each(true);
  for (gk::Level l : each.levels) {
    gk::set_level(l);
    int v = 0;
    for (int64_t m : kEdges)
      for (int64_t n : kEdges)
        for (int f = 0; f < 4; ++f)
          for (int kk = 0; kk < 2; ++kk, ++v) {
            // K walks the same edge list at other strides, so every (M, K) and (N, K) pair comes up.
            const int64_t k = kEdges[(v * 7 + f + 5 * kk) % 16];
            const GemmCase g{m, n, k, (f & 1) != 0, (f & 2) != 0, alpha_of(v), beta_of(v / 2), v % 2 == 0};
            const std::string err = gemm_error(g, serial_gemm);
            if (!err.empty()) FAIL(gk::level_name(l) << ": " << str(g) << ": " << err);
          }
  }
}

TEST_CASE("gemm at every kernel level: K, column and row blocking, threaded split", "[core]") {
  const int saved_threads = num_threads();
  set_num_threads(2);
  EachLevel each(true);
  // Past one 256-deep K chunk, a 256/512-column block and a 96/120-row A block,
  // with ragged edges everywhere.
  const int64_t shapes[][3] = {{130, 530, 600}, {97, 300, 257}, {250, 17, 513}, {7, 1030, 129}, {300, 64, 40}};
  for (gk::Level l : each.levels) {
    gk::set_level(l);
    int v = 0;
    for (auto& s : shapes)
      for (int f = 0; f < 4; ++f, ++v)
        for (bool threads : {false, true}) {
          const GemmCase g{s[0], s[1], s[2], (f & 1) != 0, (f & 2) != 0, alpha_of(v), beta_of(v), v % 2 == 1};
          const std::string err = gemm_error(g, [threads](const GemmCase& c, const float* A, int64_t lda, const float* B,
                                                     int64_t ldb, float* C, int64_t ldc, const float* bias) {
            gemm_bias(c.ta, c.tb, c.M, c.N, c.K, c.alpha, A, lda, B, ldb, c.beta, C, ldc, bias, threads);
          });
          if (!err.empty()) FAIL(gk::level_name(l) << " threads=" << threads << ": " << str(g) << ": " << err);
        }
  }
  set_num_threads(saved_threads);
}

TEST_CASE("gemm split over K (weight-gradient shapes) at every kernel level: β accumulation, odd K, bias",
          "[core]") {
  const int saved_threads = num_threads();
  set_num_threads(2);
  EachLevel each(true);
  // (M, N, K): K ≥ 2·max(M, N) takes the K split (odd K, ragged tiles, K below
  // and past one 256-deep chunk per thread); the last two stay on the row split.
  const int64_t split[][3] = {{40, 24, 1001}, {13, 130, 2049}, {96, 97, 777}, {7, 300, 1537}};
  const int64_t rows[][3] = {{130, 120, 250}, {200, 64, 300}};
  for (auto& s : split) REQUIRE(gemm_split(s[0], s[1], s[2], 2) == GemmSplit::k);
  for (auto& s : rows) REQUIRE(gemm_split(s[0], s[1], s[2], 2) == GemmSplit::output);
  for (gk::Level l : each.levels) {
    gk::set_level(l);
    int v = 0;
    for (auto& s : split)
      for (int f = 0; f < 4; ++f, ++v)
        for (float beta : {0.f, 1.f, -0.5f}) {
          // dW += dYᵀ·X is (ta, !tb); every flag goes through the same split.
          const GemmCase g{s[0], s[1], s[2], (f & 1) == 0, (f & 2) != 0, alpha_of(v), beta, v % 2 == 1};
          const std::string err = gemm_error(g, threaded_gemm);
          if (!err.empty()) FAIL(gk::level_name(l) << ": " << str(g) << ": " << err);
        }
    for (auto& s : rows) {
      const GemmCase g{s[0], s[1], s[2], true, false, 1.f, 1.f, false};
      const std::string err = gemm_error(g, threaded_gemm);
      if (!err.empty()) FAIL(gk::level_name(l) << ": " << str(g) << ": " << err);
    }
  }
  set_num_threads(saved_threads);
}

TEST_CASE("small-M x·Wᵀ kernels at every kernel level, at every M they may be given", "[core]") {
  EachLevel each(false);
  std::vector<int64_t> ms;
  for (int64_t m = 1; m <= 40; ++m) ms.push_back(m);
  for (int64_t m : {47, 48, 49, 63, 64, 65, 100, 127, 128, 129}) ms.push_back(m);
  const struct { int64_t n, k; } nk[] = {{1, 1}, {5, 17}, {6, 8}, {13, 33}, {37, 7}, {100, 70}};
  for (gk::Level l : each.levels) {
    gk::set_level(l);
    int v = 0;
    for (int64_t m : ms)
      for (auto [n, k] : nk) {
        const GemmCase g{m, n, k, false, true, alpha_of(v), beta_of(v), v % 2 == 0};
        ++v;
        std::string err = gemm_error(g, [](const GemmCase& c, const float* A, int64_t lda, const float* B, int64_t ldb,
                                       float* C, int64_t ldc, const float* bias) {
          gk::gemm_small_tb(c.M, c.N, c.K, c.alpha, A, lda, B, ldb, c.beta, C, ldc, bias);
        });
        if (!err.empty()) FAIL(gk::level_name(l) << " small_tb: " << str(g) << ": " << err);
        err = gemm_error(g, [](const GemmCase& c, const float* A, int64_t lda, const float* B, int64_t ldb, float* C,
                          int64_t ldc, const float* bias) {
          gk::gemm_dot_tb(c.M, c.N, c.K, c.alpha, A, lda, B, ldb, c.beta, C, ldc, bias);
        });
        if (!err.empty()) FAIL(gk::level_name(l) << " dot_tb: " << str(g) << ": " << err);
      }
  }
}

TEST_CASE("fma_loop runs at the vector width of the level in use (generic: the CPU's widest)", "[core]") {
  EachLevel each(true);
  for (gk::Level l : each.levels) {
    gk::set_level(l);
    const double flops = gk::fma_loop(1000);
    if (gk::best_level() == gk::Level::generic) {
      REQUIRE(flops == 0.0);
      continue;
    }
    const gk::Level width = l == gk::Level::generic ? gk::best_level() : l;
    REQUIRE(gk::fma_lanes() == (width == gk::Level::avx512 ? 16 : 8));
    const double per_round = flops / 1000 / (2.0 * gk::fma_lanes());  // independent FMAs per round
    REQUIRE(per_round >= 8);
    REQUIRE(per_round == std::floor(per_round));
  }
}
