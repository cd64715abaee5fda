// matmul / bmm / linear: values against a naive triple loop and FD gradients,
// for every transpose combination and for threaded (large) and serial sizes.
#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/grad_check.h"
#include "core/ops/matmul.h"

using namespace caslayout;

namespace {
Var rv(const Shape& s, uint64_t seed) {
  Rng r(seed);
  return Var(random_tensor(s, r));
}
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
