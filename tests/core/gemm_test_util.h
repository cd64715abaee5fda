#pragma once
// One raw-GEMM case and its check, shared by the GEMM tests of the kernels
// (test_gemm_kernels.cpp, every level) and of the dispatching gemm (test_matmul.cpp).
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/rng.h"

namespace caslayout::test {

// C = alpha·op(A)·op(B) + beta·C0 [+ bias] of an M x N x K product.
struct GemmCase {
  int64_t M, N, K;
  bool ta, tb;
  float alpha, beta;
  bool bias;
};

inline std::string str(const GemmCase& g) {
  std::ostringstream os;
  os << "M=" << g.M << " N=" << g.N << " K=" << g.K << " ta=" << g.ta << " tb=" << g.tb << " alpha=" << g.alpha
     << " beta=" << g.beta << " bias=" << g.bias;
  return os.str();
}

// Runs one case on buffers whose leading dims are padded past the logical width
// (a kernel that assumes packed rows reads the padding and fails) and returns
// "" or what went wrong: an element off by more than a float-rounding bound
// (K·eps relative to Σ|a·b|, checked in double), or a write into C's padding.
template <typename Run>
std::string gemm_error(const GemmCase& g, Run&& run) {
  Rng rng(static_cast<uint64_t>(g.M * 131 + g.N * 17 + g.K * 7 + g.ta + 2 * g.tb));
  const int64_t ar = g.ta ? g.K : g.M, ac = g.ta ? g.M : g.K, br = g.tb ? g.N : g.K, bc = g.tb ? g.K : g.N;
  const int64_t lda = ac + 3, ldb = bc + 5, ldc = g.N + 2;
  std::vector<float> A(static_cast<size_t>(ar * lda)), B(static_cast<size_t>(br * ldb)),
      C(static_cast<size_t>(g.M * ldc)), bias(static_cast<size_t>(g.N));
  for (auto& v : A) v = rng.uniform() * 2.f - 1.f;
  for (auto& v : B) v = rng.uniform() * 2.f - 1.f;
  for (auto& v : bias) v = rng.uniform() * 2.f - 1.f;
  // β == 0 must never read C: start from NaN there.
  for (auto& v : C) v = g.beta == 0.f ? std::numeric_limits<float>::quiet_NaN() : rng.uniform() * 2.f - 1.f;
  const std::vector<float> C0 = C;
  run(g, A.data(), lda, B.data(), ldb, C.data(), ldc, g.bias ? bias.data() : nullptr);
  for (int64_t i = 0; i < g.M; ++i) {
    for (int64_t j = 0; j < g.N; ++j) {
      double s = 0, mag = 0;
      for (int64_t k = 0; k < g.K; ++k) {
        const double a = g.ta ? A[static_cast<size_t>(k * lda + i)] : A[static_cast<size_t>(i * lda + k)];
        const double b = g.tb ? B[static_cast<size_t>(j * ldb + k)] : B[static_cast<size_t>(k * ldb + j)];
        s += a * b;
        mag += std::fabs(a * b);
      }
      double ref = g.alpha * s + (g.bias ? bias[static_cast<size_t>(j)] : 0.0);
      if (g.beta != 0.f) ref += double(g.beta) * C0[static_cast<size_t>(i * ldc + j)];
      const double tol = 1e-6 * (g.K + 4) * (std::fabs(g.alpha) * mag + 1.0);
      const double got = C[static_cast<size_t>(i * ldc + j)];
      if (!(std::fabs(got - ref) <= tol)) {
        std::ostringstream os;
        os << "C(" << i << ", " << j << ") = " << got << ", expected " << ref;
        return os.str();
      }
    }
    for (int64_t j = g.N; j < ldc; ++j) {
      const float now = C[static_cast<size_t>(i * ldc + j)], was = C0[static_cast<size_t>(i * ldc + j)];
      if (!(now == was || (std::isnan(now) && std::isnan(was)))) return "padding of C written at row " +
                                                                        std::to_string(i);
    }
  }
  return "";
}

}  // namespace caslayout::test
