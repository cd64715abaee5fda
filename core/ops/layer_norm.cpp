#include "core/ops/layer_norm.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/ops/simd_ops.h"
#include "core/parallel.h"

namespace caslayout {

namespace {

int64_t row_grain(int64_t c) { return std::max<int64_t>(1, 16384 / std::max<int64_t>(c, 1)); }

// x, y: (R, C); gamma, beta: (C) or null; mean, rstd: (R). Row by row
// (simd_ops_body.h: corrected two-pass mean/variance, at the CPU's width).
void layer_norm_forward(float* y, float* mean, float* rstd, const float* x, const float* gamma,
                        const float* beta, int64_t rows, int64_t c, float eps) {
  const simd_ops::isa::Table& ops = simd_ops::table();
  parallel_for(rows, row_grain(c), [&](int64_t b, int64_t e) {
    for (int64_t r = b; r < e; ++r)
      ops.layer_norm_row(y + r * c, mean + r, rstd + r, x + r * c, gamma, beta, c, eps);
  });
}

// dx += rstd·(g − mean(g) − x̂·mean(g·x̂)) with g = dy·gamma (per row);
// dgamma += Σ_r dy·x̂, dbeta += Σ_r dy. Any gradient pointer may be null.
// The parameter gradients are split over column ranges (each thread owns its
// columns), so the result does not depend on the thread count.
void layer_norm_backward(float* dx, bool dx_assign, float* dgamma, float* dbeta, const float* dy, const float* x,
                         const float* mean, const float* rstd, const float* gamma, int64_t rows,
                         int64_t c) {
  if (dx) {
    parallel_for(rows, row_grain(c), [&](int64_t b, int64_t e) {
      for (int64_t r = b; r < e; ++r) {
        const float* xr = x + r * c;
        const float* gr = dy + r * c;
        const float mu = mean[r], rs = rstd[r];
        Eigen::Map<const Eigen::ArrayXf> xa(xr, c), ga(gr, c);
        float sg, sgx;
        if (gamma) {
          Eigen::Map<const Eigen::ArrayXf> gm(gamma, c);
          sg = (ga * gm).sum();
          sgx = (ga * gm * (xa - mu)).sum() * rs;
        } else {
          sg = ga.sum();
          sgx = (ga * (xa - mu)).sum() * rs;
        }
        const float inv_c = 1.f / static_cast<float>(c);
        sg *= inv_c;
        sgx *= inv_c;
        float* dr = dx + r * c;
        if (dx_assign) {
          for (int64_t j = 0; j < c; ++j) {
            const float g = gamma ? gr[j] * gamma[j] : gr[j];
            dr[j] = rs * (g - sg - (xr[j] - mu) * rs * sgx);
          }
        } else {
          for (int64_t j = 0; j < c; ++j) {
            const float g = gamma ? gr[j] * gamma[j] : gr[j];
            dr[j] += rs * (g - sg - (xr[j] - mu) * rs * sgx);
          }
        }
      }
    });
  }
  if (dgamma || dbeta) {
    // Parallel over columns once rows·C reaches ~16k elements.
    parallel_for(c, std::max<int64_t>(1, 16384 / std::max<int64_t>(rows, 1)),
                 [&](int64_t cb, int64_t ce) {
                   for (int64_t r = 0; r < rows; ++r) {
                     const float* xr = x + r * c;
                     const float* gr = dy + r * c;
                     const float mu = mean[r], rs = rstd[r];
                     if (dgamma)
                       for (int64_t j = cb; j < ce; ++j) dgamma[j] += gr[j] * (xr[j] - mu) * rs;
                     if (dbeta)
                       for (int64_t j = cb; j < ce; ++j) dbeta[j] += gr[j];
                   }
                 });
  }
}

}  // namespace

Var layer_norm(const Var& x, const Var& gamma, const Var& beta, float eps) {
  const Tensor& xv = x.value();
  CL_CHECK(xv.ndim() >= 1 && xv.size(-1) > 0, "layer_norm: needs a non-empty last dim, got ",
           xv.shape().str());
  const int64_t c = xv.size(-1), rows = xv.numel() / c;
  if (gamma.defined())
    CL_CHECK(gamma.shape() == Shape{c}, "layer_norm: gamma ", gamma.shape().str(), " for x ",
             xv.shape().str());
  if (beta.defined())
    CL_CHECK(beta.shape() == Shape{c}, "layer_norm: beta ", beta.shape().str(), " for x ",
             xv.shape().str());
  CL_CHECK(eps > 0.f, "layer_norm: eps must be positive, got ", eps);

  Tensor y(xv.shape()), mean(Shape{rows}), rstd(Shape{rows});
  Tensor gv = gamma.defined() ? gamma.value() : Tensor();
  layer_norm_forward(y.data(), mean.data(), rstd.data(), xv.data(), gv.defined() ? gv.data() : nullptr,
                     beta.defined() ? beta.value().data() : nullptr, rows, c, eps);

  std::vector<Var> inputs{x};
  const int gi = gamma.defined() ? static_cast<int>(inputs.size()) : -1;
  if (gamma.defined()) inputs.push_back(gamma);
  const int bi = beta.defined() ? static_cast<int>(inputs.size()) : -1;
  if (beta.defined()) inputs.push_back(beta);
  Tensor xs = xv;  // the input value, kept for x̂ in the backward
  return make_result("layer_norm", y, inputs,
                     [xs, gv, mean, rstd, gi, bi, rows, c](const Tensor& dy, GradInputs& in) {
                       bool fresh = false;
                       float* dx = in.grad_for_write(0, &fresh);
                       layer_norm_backward(dx, fresh, gi >= 0 ? in.grad_or_null(gi) : nullptr,
                                           bi >= 0 ? in.grad_or_null(bi) : nullptr, dy.data(),
                                           xs.data(), mean.data(), rstd.data(),
                                           gv.defined() ? gv.data() : nullptr, rows, c);
                     });
}

}  // namespace caslayout
