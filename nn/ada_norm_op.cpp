#include "nn/ada_norm_op.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/parallel.h"

namespace caslayout::nn {

namespace {

using Arr = Eigen::Map<Eigen::ArrayXf>;
using CArr = Eigen::Map<const Eigen::ArrayXf>;

// x, y: (B, N, C); ss: (B, 2C); mean, rstd: (B·N).
void ada_layer_norm_forward(float* y, float* mean, float* rstd, const float* x, const float* ss,
                            int64_t batch, int64_t n, int64_t c, float eps) {
  const int64_t rows = batch * n;
  parallel_for(rows, std::max<int64_t>(1, 16384 / c), [&](int64_t b, int64_t e) {
    for (int64_t r = b; r < e; ++r) {
      CArr xr(x + r * c, c);
      const float mu = xr.sum() / static_cast<float>(c);
      const float var = (xr - mu).square().sum() / static_cast<float>(c);
      const float rs = 1.f / std::sqrt(var + eps);
      mean[r] = mu;
      rstd[r] = rs;
      const float* g = ss + (r / n) * 2 * c;
      CArr gamma(g, c), beta(g + c, c);
      Arr(y + r * c, c) = (xr - mu) * rs * (1.f + gamma) + beta;
    }
  });
}

// Per batch element b (so the γ/β gradients need no cross-thread reduction):
//   x̂ = (x − μ)·rstd, ĝ = dy ⊙ (1 + γ_b)
//   dx += rstd·(ĝ − mean(ĝ) − x̂·mean(ĝ ⊙ x̂))
//   dγ_b += Σ_n dy ⊙ x̂,  dβ_b += Σ_n dy
void ada_layer_norm_backward(float* dx, float* dss, const float* dy, const float* x, const float* ss,
                             const float* mean, const float* rstd, int64_t batch, int64_t n, int64_t c) {
  parallel_for(batch, std::max<int64_t>(1, 16384 / std::max<int64_t>(n * c, 1)), [&](int64_t b0, int64_t b1) {
    for (int64_t b = b0; b < b1; ++b) {
      CArr gamma(ss + b * 2 * c, c);
      for (int64_t i = 0; i < n; ++i) {
        const int64_t r = b * n + i;
        CArr xr(x + r * c, c), dr(dy + r * c, c);
        const float mu = mean[r], rs = rstd[r];
        if (dx) {
          const auto xhat = (xr - mu) * rs;
          const auto g = dr * (1.f + gamma);
          const float mg = g.sum() / static_cast<float>(c);
          const float mgx = (g * xhat).sum() / static_cast<float>(c);
          Arr(dx + r * c, c) += rs * (g - mg - xhat * mgx);
        }
        if (dss) {
          Arr(dss + b * 2 * c, c) += dr * ((xr - mu) * rs);
          Arr(dss + b * 2 * c + c, c) += dr;
        }
      }
    }
  });
}

}  // namespace

Var ada_layer_norm(const Var& x, const Var& scale_shift, float eps) {
  const Tensor& xv = x.value();
  const Tensor& sv = scale_shift.value();
  CL_CHECK(xv.ndim() >= 2 && xv.size(-1) > 0, "ada_layer_norm: x must be (B, ..., C), got ",
           xv.shape().str());
  const int64_t batch = xv.size(0), c = xv.size(-1), n = xv.numel() / (batch * c);
  CL_CHECK(sv.shape() == (Shape{batch, 2 * c}), "ada_layer_norm: scale_shift ", sv.shape().str(),
           " for x ", xv.shape().str(), ", expected ", Shape{batch, 2 * c}.str());
  CL_CHECK(eps > 0.f, "ada_layer_norm: eps must be positive, got ", eps);
  Tensor y(xv.shape()), mean(Shape{batch * n}), rstd(Shape{batch * n});
  ada_layer_norm_forward(y.data(), mean.data(), rstd.data(), xv.data(), sv.data(), batch, n, c, eps);
  Tensor xs = xv, ssv = sv;
  return make_result("ada_layer_norm", y, {x, scale_shift},
                     [xs, ssv, mean, rstd, batch, n, c](const Tensor& dy, GradInputs& in) {
                       ada_layer_norm_backward(in.grad_or_null(0), in.grad_or_null(1), dy.data(),
                                               xs.data(), ssv.data(), mean.data(), rstd.data(), batch,
                                               n, c);
                     });
}

}  // namespace caslayout::nn
