#include "nn/geglu_op.h"

#include <Eigen/Core>
#include <algorithm>
#include <unsupported/Eigen/SpecialFunctions>

#include "core/error.h"
#include "core/parallel.h"

namespace caslayout::nn {

namespace {

using Arr = Eigen::Map<Eigen::ArrayXf>;
using CArr = Eigen::Map<const Eigen::ArrayXf>;
constexpr float kInvSqrt2 = 0.70710678118654752f;
constexpr float kInvSqrt2Pi = 0.39894228040143268f;

int64_t row_grain(int64_t hidden) { return std::max<int64_t>(1, 32768 / std::max<int64_t>(hidden, 1)); }

// h: (R, 2H), out: (R, H)
void geglu_forward(float* out, const float* h, int64_t rows, int64_t hidden) {
  parallel_for(rows, row_grain(hidden), [&](int64_t b, int64_t e) {
    for (int64_t r = b; r < e; ++r) {
      CArr a(h + r * 2 * hidden, hidden), g(h + r * 2 * hidden + hidden, hidden);
      Arr(out + r * hidden, hidden) = a * (0.5f * g * (1.f + (g * kInvSqrt2).erf()));
    }
  });
}

// dh: (R, 2H) += [dy ⊙ GELU(g) ; dy ⊙ a ⊙ GELU'(g)], GELU'(g) = Φ(g) + g·φ(g).
void geglu_backward(float* dh, const float* dy, const float* h, int64_t rows, int64_t hidden) {
  parallel_for(rows, row_grain(hidden), [&](int64_t b, int64_t e) {
    thread_local Eigen::ArrayXf phi_cdf;  // Φ(g) of one row, evaluated once for both halves
    phi_cdf.resize(hidden);
    for (int64_t r = b; r < e; ++r) {
      CArr a(h + r * 2 * hidden, hidden), g(h + r * 2 * hidden + hidden, hidden);
      CArr d(dy + r * hidden, hidden);
      Arr da(dh + r * 2 * hidden, hidden), dg(dh + r * 2 * hidden + hidden, hidden);
      phi_cdf = 0.5f * (1.f + (g * kInvSqrt2).erf());
      da += d * g * phi_cdf;
      dg += d * a * (phi_cdf + g * kInvSqrt2Pi * (-0.5f * g * g).exp());
    }
  });
}

}  // namespace

Var geglu(const Var& h) {
  const Tensor& hv = h.value();
  CL_CHECK(hv.ndim() >= 1 && hv.size(-1) > 0 && hv.size(-1) % 2 == 0,
           "geglu: last dim must be even and positive, got ", hv.shape().str());
  const int64_t hidden = hv.size(-1) / 2, rows = hv.numel() / (2 * hidden);
  Shape os = hv.shape();
  os.at(-1) = hidden;
  Tensor out(os);
  geglu_forward(out.data(), hv.data(), rows, hidden);
  Tensor hs = hv;
  return make_result("geglu", out, {h}, [hs, rows, hidden](const Tensor& dy, GradInputs& in) {
    if (float* dh = in.grad_or_null(0)) geglu_backward(dh, dy.data(), hs.data(), rows, hidden);
  });
}

}  // namespace caslayout::nn
