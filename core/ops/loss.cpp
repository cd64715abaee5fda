#include "core/ops/loss.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/parallel.h"

namespace caslayout {

namespace {

// How a loss mask lines up with its (..., C) operand: one mask value per
// element (per = 1), per row of C (per = C), or none.
struct MaskLayout {
  const float* m = nullptr;
  int64_t per = 1;
  float at(int64_t i) const { return m ? m[i / per] : 1.f; }
};

MaskLayout mask_layout(const char* op, const Shape& x, const Tensor& mask) {
  MaskLayout ml;
  if (!mask.defined()) return ml;
  ml.m = mask.data();
  if (mask.shape() == x) return ml;
  CL_CHECK(x.ndim() >= 1, op, ": mask ", mask.shape().str(), " for a 0-dim input");
  Shape rows;
  for (int d = 0; d + 1 < x.ndim(); ++d) rows.push_back(x[d]);
  Shape rows1 = rows;
  rows1.push_back(1);
  CL_CHECK(mask.shape() == rows || mask.shape() == rows1, op, ": mask ",
           mask.shape().str(), " fits neither ", x.str(), " (per element) nor ", rows.str(),
           " (per row)");
  ml.per = x.back();
  return ml;
}

float scalar_grad(const Tensor& dy) { return dy.data()[0]; }

}  // namespace

Var masked_mse(const Var& pred, const Var& target, const Tensor& mask, float normaliser) {
  const Tensor& p = pred.value();
  const Tensor& t = target.value();
  CL_CHECK(p.shape() == t.shape(), "masked_mse: pred ", p.shape().str(), " vs target ",
           t.shape().str());
  CL_CHECK(normaliser > 0.f, "masked_mse: normaliser must be positive, got ", normaliser);
  const MaskLayout ml = mask_layout("masked_mse", p.shape(), mask);
  const int64_t n = p.numel();
  double s = 0;
  for (int64_t i = 0; i < n; ++i) {
    const float w = ml.at(i);
    if (w == 0.f) continue;
    const double d = double(p[i]) - double(t[i]);
    s += double(w) * d * d;
  }
  Tensor out = Tensor::full(Shape{1}, static_cast<float>(s / normaliser));
  Tensor ps = p, ts = t, ms = mask;
  return make_result("masked_mse", out, {pred, target},
                     [ps, ts, ms, ml, n, normaliser](const Tensor& dy, GradInputs& in) {
                       float* dp = in.grad_or_null(0);
                       float* dt = in.grad_or_null(1);
                       const float c = 2.f * scalar_grad(dy) / normaliser;
                       for (int64_t i = 0; i < n; ++i) {
                         const float g = c * ml.at(i) * (ps[i] - ts[i]);
                         if (dp) dp[i] += g;
                         if (dt) dt[i] -= g;
                       }
                     });
}

Var cross_entropy(const Var& logits, const IndexTensor& targets, const CrossEntropyOptions& opt) {
  const Tensor& x = logits.value();
  CL_CHECK(x.ndim() >= 1 && x.size(-1) > 0, "cross_entropy: logits need a class dim, got ",
           x.shape().str());
  const int64_t k = x.size(-1), rows = x.numel() / k;
  CL_CHECK(targets.numel() == rows, "cross_entropy: ", targets.numel(), " targets for ", rows,
           " rows of logits ", x.shape().str());
  const float* cw = nullptr;
  if (opt.class_weights.defined()) {
    CL_CHECK(opt.class_weights.shape() == Shape{k}, "cross_entropy: class_weights ",
             opt.class_weights.shape().str(), " for ", k, " classes");
    cw = opt.class_weights.data();
  }
  const float* rm = nullptr;
  if (opt.row_mask.defined()) {
    CL_CHECK(opt.row_mask.numel() == rows, "cross_entropy: row_mask ", opt.row_mask.shape().str(),
             " for ", rows, " rows");
    rm = opt.row_mask.data();
  }
  // Per-row weight (0 = row dropped) and log-sum-exp, kept for the backward.
  std::vector<float> w(static_cast<size_t>(rows)), lse(static_cast<size_t>(rows));
  for (int64_t r = 0; r < rows; ++r) {
    const int32_t t = targets[r];
    float wr = 0.f;
    if (t != opt.ignore_index && (!rm || rm[r] != 0.f)) {
      CL_CHECK(t >= 0 && t < k, "cross_entropy: target ", t, " at row ", r, " outside [0, ", k,
               ") and not the ignore index ", opt.ignore_index);
      wr = cw ? cw[t] : 1.f;
    }
    w[static_cast<size_t>(r)] = wr;
  }
  // Rows in parallel (the relation VAE has one per edge), each row's loss kept
  // apart and summed serially afterwards so the total is thread-count independent.
  std::vector<double> row_loss(static_cast<size_t>(rows), 0.0);
  const float* xp = x.data();
  parallel_for(rows, std::max<int64_t>(1, 8192 / k), [&](int64_t b, int64_t e) {
    for (int64_t r = b; r < e; ++r) {
      const float wr = w[static_cast<size_t>(r)];
      if (wr == 0.f) continue;
      const float* xr = xp + r * k;
      const float mx = *std::max_element(xr, xr + k);
      float s = 0.f;
      for (int64_t j = 0; j < k; ++j) s += std::exp(xr[j] - mx);
      const float l = mx + std::log(s);
      lse[static_cast<size_t>(r)] = l;
      row_loss[static_cast<size_t>(r)] = double(wr) * (double(l) - double(xr[targets[r]]));
    }
  });
  double loss = 0, wsum = 0;
  for (int64_t r = 0; r < rows; ++r) {
    loss += row_loss[static_cast<size_t>(r)];
    wsum += w[static_cast<size_t>(r)];
  }
  const float inv_w = wsum > 0 ? static_cast<float>(1.0 / wsum) : 0.f;
  Tensor out = Tensor::full(Shape{1}, static_cast<float>(loss * inv_w));
  Tensor xs = x;
  return make_result("cross_entropy", out, {logits},
                     [xs, targets, w, lse, inv_w, rows, k](const Tensor& dy, GradInputs& in) {
                       float* dx = in.grad_or_null(0);
                       if (!dx || inv_w == 0.f) return;
                       const float g = scalar_grad(dy) * inv_w;
                       parallel_for(rows, std::max<int64_t>(1, 8192 / k), [&](int64_t b, int64_t e) {
                         for (int64_t r = b; r < e; ++r) {
                           const float wr = w[static_cast<size_t>(r)];
                           if (wr == 0.f) continue;
                           const float* xr = xs.data() + r * k;
                           float* dr = dx + r * k;
                           const float l = lse[static_cast<size_t>(r)], c = g * wr;
                           for (int64_t j = 0; j < k; ++j) dr[j] += c * std::exp(xr[j] - l);
                           dr[targets[r]] -= c;
                         }
                       });
                     });
}

Var kl_normal(const Var& mu, const Var& logvar, const Tensor& mask, float normaliser) {
  const Tensor& m = mu.value();
  const Tensor& lv = logvar.value();
  CL_CHECK(m.shape() == lv.shape(), "kl_normal: mu ", m.shape().str(), " vs logvar ",
           lv.shape().str());
  CL_CHECK(normaliser > 0.f, "kl_normal: normaliser must be positive, got ", normaliser);
  const MaskLayout ml = mask_layout("kl_normal", m.shape(), mask);
  const int64_t n = m.numel();
  double s = 0;
  for (int64_t i = 0; i < n; ++i) {
    const float w = ml.at(i);
    if (w == 0.f) continue;
    const double a = m[i], b = lv[i];
    s += double(w) * 0.5 * (a * a + std::exp(b) - 1.0 - b);
  }
  Tensor out = Tensor::full(Shape{1}, static_cast<float>(s / normaliser));
  Tensor ms = m, ls = lv, mk = mask;
  return make_result("kl_normal", out, {mu, logvar},
                     [ms, ls, mk, ml, n, normaliser](const Tensor& dy, GradInputs& in) {
                       float* dm = in.grad_or_null(0);
                       float* dl = in.grad_or_null(1);
                       const float c = scalar_grad(dy) / normaliser;
                       for (int64_t i = 0; i < n; ++i) {
                         const float w = c * ml.at(i);
                         if (w == 0.f) continue;
                         if (dm) dm[i] += w * ms[i];
                         if (dl) dl[i] += w * 0.5f * (std::exp(ls[i]) - 1.f);
                       }
                     });
}

}  // namespace caslayout
