// The row kernels of simd_ops_isa.h, written once on Eigen's array expressions
// (its vectorised exp and erf) and compiled once per instruction set: the file
// that includes it defines CASLAYOUT_SIMD_OPS_TABLE (the table's name) first.
//
// The per-ISA files include it after `#define Eigen caslayout_eigen_<isa>`: Eigen
// is all templates, and a copy of, say, dense_assignment_loop<...>::run compiled
// for AVX-512 would otherwise share its mangled name with the SSE2 copy of every
// other file, and the linker could keep the AVX-512 one for the whole program
// (gemm_kernels_isa.h explains that hazard). Renamed, every Eigen function of an
// ISA file is its own. For the same reason the code below calls nothing from std.
// No include guard: each translation unit includes it exactly once.
#include <Eigen/Core>
#include <cstdint>
#include <unsupported/Eigen/SpecialFunctions>

#include "core/ops/simd_ops_isa.h"

namespace caslayout::simd_ops::isa {

namespace {

using Row = Eigen::Map<Eigen::Array<float, Eigen::Dynamic, 1>>;
using ConstRow = Eigen::Map<const Eigen::Array<float, Eigen::Dynamic, 1>>;
// Subtracted from masked logits when taking the row max; far below any real logit.
constexpr float kMaskedOffset = 1e30f;
constexpr float kInvSqrt2 = 0.70710678118654752f;
constexpr float kInvSqrt2Pi = 0.39894228040143268f;

void softmax_row(float* row, int64_t n) {
  Row r(row, n);
  r = (r - r.maxCoeff()).exp();
  r *= 1.f / r.sum();
}

// Masked logits are never sent through exp as -inf: Eigen's exp turns very
// negative inputs into denormals, and denormal arithmetic made a 20%-masked
// batch ~8x slower. Instead t = keep·(s − max) is 0 for masked keys, and
// p = exp(t)·keep zeroes them exactly.
void masked_softmax_row(float* row, const float* keep, int64_t n) {
  Row r(row, n);
  ConstRow kp(keep, n);
  if (kp.sum() == 0.f) {
    r.setZero();
    return;
  }
  const float mx = (r + (kp - 1.f) * kMaskedOffset).maxCoeff();
  r = (kp * (r - mx)).exp() * kp;
  r *= 1.f / r.sum();
}

void gelu_forward(const float* x, float* y, int64_t n) {
  ConstRow xs(x, n);
  Row(y, n) = 0.5f * xs * (1.f + (xs * kInvSqrt2).erf());
}

// d/dx [x Φ(x)] = Φ(x) + x φ(x)
void gelu_backward(const float* x, const float* dy, float* dx, int64_t n, bool assign) {
  ConstRow xs(x, n), g(dy, n);
  auto d = g * (0.5f * (1.f + (xs * kInvSqrt2).erf()) + xs * kInvSqrt2Pi * (-0.5f * xs.square()).exp());
  if (assign) Row(dx, n) = d;
  else Row(dx, n) += d;
}

// Corrected two-pass mean/variance (stable for rows with a large offset). The
// row reductions go through Eigen: a plain `s += x[j]` loop is a serial float
// dependency chain (no reassociation without -ffast-math), ~7x slower.
void layer_norm_row(float* y, float* mean, float* rstd, const float* x, const float* gamma, const float* beta,
                    int64_t c, float eps) {
  ConstRow xa(x, c);
  const float inv_c = 1.f / static_cast<float>(c);
  const float mu0 = xa.sum() * inv_c;
  // The second pass also sums x − mu0, which removes the rounding error of mu0
  // (large for rows with a big common offset).
  const float d1 = (xa - mu0).sum();
  const float d2 = (xa - mu0).square().sum();
  const float mu = mu0 + d1 * inv_c;
  const float v = (d2 - d1 * d1 * inv_c) * inv_c;
  const float var = 0.f < v ? v : 0.f;  // std::max(0.f, v), NaN included
  const float rs = 1.f / __builtin_sqrtf(var + eps);
  *mean = mu;
  *rstd = rs;
  if (gamma && beta) {
    for (int64_t j = 0; j < c; ++j) y[j] = (x[j] - mu) * rs * gamma[j] + beta[j];
  } else if (gamma) {
    for (int64_t j = 0; j < c; ++j) y[j] = (x[j] - mu) * rs * gamma[j];
  } else if (beta) {
    for (int64_t j = 0; j < c; ++j) y[j] = (x[j] - mu) * rs + beta[j];
  } else {
    for (int64_t j = 0; j < c; ++j) y[j] = (x[j] - mu) * rs;
  }
}

}  // namespace

extern const Table CASLAYOUT_SIMD_OPS_TABLE;
const Table CASLAYOUT_SIMD_OPS_TABLE = {CASLAYOUT_SIMD_OPS_NAME, softmax_row,    masked_softmax_row,
                                        gelu_forward,            gelu_backward, layer_norm_row};

}  // namespace caslayout::simd_ops::isa
