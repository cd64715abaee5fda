#pragma once
// Fused elementwise kernels of the samplers (internal to diffusion/). Every solver
// update is a linear combination out = Σ_k c_k src_k of at most kMaxTerms arrays with
// coefficients computed once per step in double, so a step is one pass over the
// state. `out` may alias src[0] (in-place update of x): each element is read before
// it is written, so the loop is safe to vectorise (ivdep).
#include <cmath>
#include <cstddef>
#include <utility>

#include "core/error.h"

namespace caslayout::diffusion::kernels {

constexpr int kMaxTerms = 6;

template <typename S, int K>
inline void combine_fixed(S* out, const S* const* src, const double* coef, size_t n) {
  S c[K];
  const S* p[K];
  for (int k = 0; k < K; ++k) c[k] = static_cast<S>(coef[k]), p[k] = src[k];
#pragma GCC ivdep
  for (size_t i = 0; i < n; ++i) {
    S acc = c[0] * p[0][i];
    for (int k = 1; k < K; ++k) acc += c[k] * p[k][i];
    out[i] = acc;
  }
}

// out[i] = Σ_{k<terms} coef[k] * src[k][i]
template <typename S>
inline void combine(S* out, int terms, const S* const* src, const double* coef, size_t n) {
  switch (terms) {
    case 1:
      combine_fixed<S, 1>(out, src, coef, n);
      return;
    case 2:
      combine_fixed<S, 2>(out, src, coef, n);
      return;
    case 3:
      combine_fixed<S, 3>(out, src, coef, n);
      return;
    case 4:
      combine_fixed<S, 4>(out, src, coef, n);
      return;
    case 5:
      combine_fixed<S, 5>(out, src, coef, n);
      return;
    case 6:
      combine_fixed<S, 6>(out, src, coef, n);
      return;
    default:
      CL_CHECK(false, "combine with ", terms, " terms");
  }
}

// Small builder so solver code reads as "x = a*x + b*m0 + ...".
template <typename S>
struct Combination {
  const S* src[kMaxTerms];
  double coef[kMaxTerms];
  int terms = 0;
  Combination& add(double c, const S* p) {
    CL_CHECK(terms < kMaxTerms, "too many terms");
    src[terms] = p;
    coef[terms] = c;
    ++terms;
    return *this;
  }
  void write(S* out, size_t n) const { combine(out, terms, src, coef, n); }
};

template <typename S>
inline void clip(S* x, size_t n, double r) {
  const S lo = static_cast<S>(-r), hi = static_cast<S>(r);
  for (size_t i = 0; i < n; ++i) x[i] = x[i] < lo ? lo : (x[i] > hi ? hi : x[i]);
}

// Solves the k x k system a y = b (k <= 3) by Gaussian elimination with partial pivoting.
inline void solve_small(int k, double a[3][3], double* b, double* y) {
  for (int col = 0; col < k; ++col) {
    int piv = col;
    for (int r = col + 1; r < k; ++r)
      if (std::fabs(a[r][col]) > std::fabs(a[piv][col])) piv = r;
    CL_CHECK(a[piv][col] != 0, "singular UniPC system");
    if (piv != col) {
      for (int c = 0; c < k; ++c) std::swap(a[col][c], a[piv][c]);
      std::swap(b[col], b[piv]);
    }
    for (int r = col + 1; r < k; ++r) {
      const double f = a[r][col] / a[col][col];
      for (int c = col; c < k; ++c) a[r][c] -= f * a[col][c];
      b[r] -= f * b[col];
    }
  }
  for (int r = k - 1; r >= 0; --r) {
    double s = b[r];
    for (int c = r + 1; c < k; ++c) s -= a[r][c] * y[c];
    y[r] = s / a[r][r];
  }
}

}  // namespace caslayout::diffusion::kernels
