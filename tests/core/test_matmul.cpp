// matmul / bmm / linear: values against a naive triple loop and FD gradients,
// for every transpose combination and for threaded (large) and serial sizes.
#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/grad_check.h"
#include "core/ops/gemm_kernels.h"
#include "core/ops/matmul.h"
#include "core/parallel.h"
#include "tests/core/gemm_test_util.h"
#include "tests/core/op_test_util.h"

#include <cmath>
#include <limits>
#include <vector>

using namespace caslayout;
using namespace caslayout::test;

namespace {
// Reference C = op(A) op(B) in double.
std::vector<double> naive(const Tensor& a, const Tensor& b, bool ta, bool tb) {
  int64_t M = ta ? a.size(1) : a.size(0), K = ta ? a.size(0) : a.size(1);
  int64_t N = tb ? b.size(0) : b.size(1);
  std::vector<double> c(static_cast<size_t>(M * N));
  for (int64_t i = 0; i < M; ++i)
    for (int64_t j = 0; j < N; ++j) {
      double s = 0;
      for (int64_t k = 0; k < K; ++k)
        s += double(ta ? a.at({k, i}) : a.at({i, k})) * double(tb ? b.at({j, k}) : b.at({k, j}));
      c[static_cast<size_t>(i * N + j)] = s;
    }
  return c;
}
}  // namespace

TEST_CASE("matmul values for all transpose flags, serial and threaded sizes", "[core]") {
  for (int64_t n : {5, 130}) {  // 130^3·2 > 1 MFLOP: exercises the threaded split
    for (int f = 0; f < 4; ++f) {
      bool ta = f & 1, tb = f & 2;
      int64_t M = n, K = n + 3, N = n - 2;
      Var a = rv(ta ? Shape{K, M} : Shape{M, K}, 1), b = rv(tb ? Shape{N, K} : Shape{K, N}, 2);
      Tensor c = matmul(a, b, ta, tb).value();
      auto ref = naive(a.value(), b.value(), ta, tb);
      double err = 0;
      for (size_t i = 0; i < ref.size(); ++i) err = std::max(err, std::fabs(ref[i] - c[static_cast<int64_t>(i)]));
      INFO("n=" << n << " ta=" << ta << " tb=" << tb);
      REQUIRE(err < 1e-3);
    }
  }
}

TEST_CASE("matmul, bmm, linear gradients", "[grad]") {
  for (int f = 0; f < 4; ++f) {
    bool ta = f & 1, tb = f & 2;
    auto rep = grad_check("matmul",
                          [ta, tb](std::vector<Var>& v) { return matmul(v[0], v[1], ta, tb); },
                          {rv(ta ? Shape{4, 3} : Shape{3, 4}, 3), rv(tb ? Shape{5, 4} : Shape{4, 5}, 4)});
    INFO(rep.text);
    REQUIRE(rep.ok);
    auto rep2 = grad_check("bmm", [ta, tb](std::vector<Var>& v) { return bmm(v[0], v[1], ta, tb); },
                           {rv(ta ? Shape{2, 3, 4, 3} : Shape{2, 3, 3, 4}, 5),
                            rv(tb ? Shape{2, 3, 5, 4} : Shape{2, 3, 4, 5}, 6)});
    INFO(rep2.text);
    REQUIRE(rep2.ok);
  }
  auto rep = grad_check("linear", [](std::vector<Var>& v) { return linear(v[0], v[1], v[2]); },
                        {rv({2, 3, 6}, 7), rv({4, 6}, 8), rv({4}, 9)});
  INFO(rep.text);
  REQUIRE(rep.ok);
  auto rep_nb = grad_check("linear_nobias", [](std::vector<Var>& v) { return linear(v[0], v[1]); },
                           {rv({5, 6}, 10), rv({3, 6}, 11)});
  INFO(rep_nb.text);
  REQUIRE(rep_nb.ok);
}

TEST_CASE("linear on a large batch equals the serial product (threaded split is exact)", "[core]") {
  Var x = rv({1024, 64}, 12), w = rv({96, 64}, 13), b = rv({96}, 14);
  Tensor y = linear(x, w, b).value();
  Tensor ys(y.shape());
  gemm(false, true, 1024, 96, 64, 1.f, x.value().data(), 64, w.value().data(), 64, 0.f, ys.data(), 96,
       false);
  for (int64_t r = 0; r < 1024; ++r)
    for (int64_t c = 0; c < 96; ++c) ys[r * 96 + c] += b.value()[c];
  REQUIRE(max_rel_diff(y, ys) < 1e-6);
  REQUIRE_THROWS_AS(linear(x, rv({96, 63}, 1)), InternalError);
}

namespace {
// A raw-GEMM case (tests/core/gemm_test_util.h) as a Catch2 requirement.
template <typename Gemm>
void check_gemm(const GemmCase& g, Gemm&& run) {
  const std::string err = gemm_error(g, run);
  INFO(str(g) << ": " << err);
  REQUIRE(err.empty());
}

std::vector<GemmCase> small_m_cases(bool ta, bool tb) {
  std::vector<GemmCase> cases;
  // Every M around the kernels' tile edges (4-row dot tiles, 16/32-row chunks,
  // the dot-product tail after a full chunk), odd K and N around 12-column tiles.
  const int64_t ms[] = {1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 24, 31, 32, 33, 40, 41, 47, 63, 64, 65, 100, 128, 129};
  const struct { int64_t n, k; } nk[] = {{1, 1}, {5, 17}, {12, 16}, {13, 33}, {37, 7}, {100, 70}};
  int v = 0;
  for (int64_t m : ms)
    for (auto [n, k] : nk) {
      const float alpha = (v % 3 == 0) ? 1.f : (v % 3 == 1 ? 0.75f : -1.5f);
      const float beta = (v % 4 == 0) ? 0.f : (v % 4 == 1 ? 1.f : (v % 4 == 2 ? 0.f : -0.5f));
      cases.push_back({m, n, k, ta, tb, alpha, beta, (v % 2) == 0});
      ++v;
    }
  return cases;
}
}  // namespace

TEST_CASE("gemm on small M (batch-1 shapes): every transpose flag, alpha, beta, bias, strides", "[core]") {
  for (int f = 0; f < 4; ++f)
    for (const GemmCase& g : small_m_cases(f & 1, f & 2))
      check_gemm(g, [](const GemmCase& c, const float* A, int64_t lda, const float* B, int64_t ldb, float* C,
                       int64_t ldc, const float* bias) {
        gemm_bias(c.ta, c.tb, c.M, c.N, c.K, c.alpha, A, lda, B, ldb, c.beta, C, ldc, bias, false);
      });
}

TEST_CASE("small-M kernels of x·Wᵀ on their own, at every M they may be given", "[core]") {
  if (!gemm_kernels::available()) return;  // Eigen build: gemm() above covered the fallback
  for (const GemmCase& g : small_m_cases(false, true)) {
    check_gemm(g, [](const GemmCase& c, const float* A, int64_t lda, const float* B, int64_t ldb, float* C,
                     int64_t ldc, const float* bias) {
      gemm_kernels::gemm_small_tb(c.M, c.N, c.K, c.alpha, A, lda, B, ldb, c.beta, C, ldc, bias);
    });
    check_gemm(g, [](const GemmCase& c, const float* A, int64_t lda, const float* B, int64_t ldb, float* C,
                     int64_t ldc, const float* bias) {
      gemm_kernels::gemm_dot_tb(c.M, c.N, c.K, c.alpha, A, lda, B, ldb, c.beta, C, ldc, bias);
    });
  }
}

TEST_CASE("linear at the reference denoiser's batch-1 shapes, split over 2 threads, equals the serial product",
          "[core]") {
  const int saved = num_threads();
  set_num_threads(2);
  // (M, in, out): fused QKV, context KV, FFN in/out, the 32-feature output.
  const int64_t shapes[][3] = {{32, 256, 768}, {64, 256, 512}, {32, 256, 1024}, {32, 1024, 256}, {32, 256, 32},
                               {1, 256, 256}};
  for (auto& s : shapes) {
    Var x = rv({s[0], s[1]}, 20), w = rv({s[2], s[1]}, 21), b = rv({s[2]}, 22);
    Tensor y = linear(x, w, b).value();
    auto ref = naive(x.value(), w.value(), false, true);
    double err = 0;
    for (int64_t r = 0; r < s[0]; ++r)
      for (int64_t c = 0; c < s[2]; ++c)
        err = std::max(err, std::fabs(ref[static_cast<size_t>(r * s[2] + c)] + b.value()[c] - y[r * s[2] + c]));
    INFO("M=" << s[0] << " in=" << s[1] << " out=" << s[2]);
    REQUIRE(err < 1e-4);
  }
  set_num_threads(saved);
}
