// The row kernels of core/ops/simd_ops.h at every level this CPU runs, each
// against the generic copy (the project's flags) on the same inputs: row lengths
// 1 to 70 (vector bodies and tails of 4, 8 and 16 lanes) at an odd offset
// (unaligned rows), within float tolerance; masked keys of a softmax, and every
// key of a fully masked row, exactly 0.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <vector>

#include "core/ops/gemm_kernels.h"
#include "core/ops/simd_ops.h"
#include "core/rng.h"

using namespace caslayout;
namespace gk = caslayout::gemm_kernels;

namespace {

constexpr int64_t kMaxLen = 70;
constexpr int64_t kOffset = 3;  // floats: rows start off every vector boundary

std::vector<float> uniform(int64_t n, uint64_t seed, float lo, float hi) {
  Rng r(seed);
  std::vector<float> v(static_cast<size_t>(n + kOffset));
  for (float& x : v) x = lo + (hi - lo) * r.uniform();
  return v;
}

std::vector<float> keep_mask(int64_t n, uint64_t seed, bool none) {
  Rng r(seed);
  std::vector<float> v(static_cast<size_t>(n + kOffset));
  for (float& x : v) x = (!none && r.uniform() < 0.7) ? 1.f : 0.f;
  return v;
}

// |a − b| ≤ tol·(1 + |b|) over n floats from kOffset.
void require_close(const std::vector<float>& a, const std::vector<float>& b, int64_t n, float tol) {
  for (int64_t j = kOffset; j < kOffset + n; ++j) {
    INFO("element " << j - kOffset << " of " << n << ": " << std::setprecision(9) << a[j] << " against " << b[j]);
    REQUIRE(std::fabs(a[j] - b[j]) <= tol * (1.f + std::fabs(b[j])));
  }
}

// The levels with a copy of their own (not generic) that this CPU runs.
std::vector<gk::Level> isa_levels() {
  std::vector<gk::Level> out;
  for (gk::Level l : {gk::Level::avx512, gk::Level::avx2})
    if (gk::cpu_supports(l) && simd_ops::table_of(l)) out.push_back(l);
  return out;
}

const simd_ops::isa::Table& generic() { return *simd_ops::table_of(gk::Level::generic); }

// check(table, n) for the table of every level isa_levels() lists and every row width 1..kMaxLen.
template <typename Check>
void for_each_level_and_width(Check check) {
  for (gk::Level l : isa_levels()) {
    const simd_ops::isa::Table& t = *simd_ops::table_of(l);
    INFO("level " << t.name);
    for (int64_t n = 1; n <= kMaxLen; ++n) {
      INFO("n = " << n);
      check(t, n);
    }
  }
}

}  // namespace

TEST_CASE("simd_ops: softmax rows at every level match generic", "[core]") {
  for_each_level_and_width([](const simd_ops::isa::Table& t, int64_t n) {
    const std::vector<float> s = uniform(n, 10 + n, -8.f, 8.f);
    std::vector<float> want = s, got = s;
    generic().softmax_row(want.data() + kOffset, n);
    t.softmax_row(got.data() + kOffset, n);
    require_close(got, want, n, 1e-6f);
    for (bool none : {false, true}) {
      const std::vector<float> keep = keep_mask(n, 20 + n, none);
      want = s;
      got = s;
      generic().masked_softmax_row(want.data() + kOffset, keep.data() + kOffset, n);
      t.masked_softmax_row(got.data() + kOffset, keep.data() + kOffset, n);
      require_close(got, want, n, 1e-6f);
      for (int64_t j = kOffset; j < kOffset + n; ++j)
        if (keep[j] == 0.f) REQUIRE(got[j] == 0.f);
    }
  });
}

TEST_CASE("simd_ops: GELU forward and backward at every level match generic", "[core]") {
  for_each_level_and_width([](const simd_ops::isa::Table& t, int64_t n) {
    const std::vector<float> x = uniform(n, 30 + n, -6.f, 6.f), dy = uniform(n, 40 + n, -1.f, 1.f);
    std::vector<float> want(x.size(), 0.f), got(x.size(), 0.f);
    generic().gelu_forward(x.data() + kOffset, want.data() + kOffset, n);
    t.gelu_forward(x.data() + kOffset, got.data() + kOffset, n);
    // Eigen's erf is within ~2e-7 of the true value, times |x| ≤ 6 here, and the
    // vector and scalar (tail) paths round differently.
    constexpr float kGeluTol = 5e-6f;
    require_close(got, want, n, kGeluTol);
    for (bool assign : {true, false}) {
      std::vector<float> want_dx = uniform(n, 50 + n, -1.f, 1.f), got_dx = want_dx;
      generic().gelu_backward(x.data() + kOffset, dy.data() + kOffset, want_dx.data() + kOffset, n, assign);
      t.gelu_backward(x.data() + kOffset, dy.data() + kOffset, got_dx.data() + kOffset, n, assign);
      require_close(got_dx, want_dx, n, kGeluTol);
    }
  });
}

TEST_CASE("simd_ops: LayerNorm rows at every level match generic", "[core]") {
  for_each_level_and_width([](const simd_ops::isa::Table& t, int64_t n) {
    // A large common offset: the corrected two-pass variance must hold at every width.
    const std::vector<float> x = uniform(n, 60 + n, 99.f, 101.f);
    const std::vector<float> gamma = uniform(n, 70 + n, 0.5f, 1.5f), beta = uniform(n, 80 + n, -1.f, 1.f);
    for (int affine = 0; affine < 4; ++affine) {
      INFO("gamma " << (affine & 1) << ", beta " << (affine >> 1));
      const float* g = (affine & 1) ? gamma.data() + kOffset : nullptr;
      const float* b = (affine & 2) ? beta.data() + kOffset : nullptr;
      std::vector<float> want(x.size(), 0.f), got(x.size(), 0.f);
      float want_mean = 0.f, want_rstd = 0.f, got_mean = 0.f, got_rstd = 0.f;
      generic().layer_norm_row(want.data() + kOffset, &want_mean, &want_rstd, x.data() + kOffset, g, b, n, 1e-5f);
      t.layer_norm_row(got.data() + kOffset, &got_mean, &got_rstd, x.data() + kOffset, g, b, n, 1e-5f);
      REQUIRE(std::fabs(got_mean - want_mean) <= 1e-6f * std::fabs(want_mean));
      REQUIRE(std::fabs(got_rstd - want_rstd) <= 1e-3f * want_rstd);
      require_close(got, want, n, 1e-3f);
    }
  });
}

TEST_CASE("simd_ops: the table in use follows the build and the GEMM level", "[core]") {
#if defined(__AVX2__)
  CHECK(&simd_ops::table() == simd_ops::table_of(gk::Level::generic));  // native build: its own Eigen
#else
  if (!std::getenv("CASLAYOUT_SIMD_OPS")) CHECK(&simd_ops::table() == simd_ops::table_of(gk::level()));
#endif
}
