#include "core/ops/softmax.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/parallel.h"

namespace caslayout {

namespace {

using RowArray = Eigen::Map<Eigen::Array<float, 1, Eigen::Dynamic>>;
constexpr float kNegInf = -std::numeric_limits<float>::infinity();

// Rows per parallel chunk: a row of K costs ~K exps, keep chunks above ~16k.
int64_t row_grain(int64_t k) { return std::max<int64_t>(1, 16384 / std::max<int64_t>(k, 1)); }

void check_mask(const char* op, const Tensor& x, const Tensor& mask) {
  CL_CHECK(x.ndim() >= 1 && x.size(-1) > 0, op, ": needs a non-empty last dim, got ", x.shape().str());
  if (mask.defined())
    CL_CHECK(mask.shape() == x.shape(), op, ": mask ", mask.shape().str(), " vs x ", x.shape().str());
}

// One row of the masked softmax forward. y receives p (or log p when `log_out`);
// masked entries and all-masked rows get 0. Returns false if the row is all masked.
bool softmax_row_forward(float* y, const float* x, const float* m, int64_t k, bool log_out) {
  float mx = kNegInf;
  if (m) {
    for (int64_t j = 0; j < k; ++j) {
      y[j] = m[j] != 0.f ? x[j] : kNegInf;
      mx = std::max(mx, y[j]);
    }
  } else {
    std::copy(x, x + k, y);
    for (int64_t j = 0; j < k; ++j) mx = std::max(mx, y[j]);
  }
  RowArray row(y, k);
  if (mx == kNegInf) {
    row.setZero();
    return false;
  }
  row -= mx;  // masked entries stay -inf
  if (log_out) {
    float sum = row.exp().sum();
    row -= std::log(sum);
  } else {
    row = row.exp();
    float inv = 1.f / row.sum();
    row *= inv;
  }
  // Masked entries to exact 0 (exp(-inf) is 0 already; log p is -inf -> 0).
  if (m)
    for (int64_t j = 0; j < k; ++j)
      if (m[j] == 0.f) y[j] = 0.f;
  return true;
}

}  // namespace

Var softmax(const Var& x, const Tensor& mask) {
  check_mask("softmax", x.value(), mask);
  const Tensor& xv = x.value();
  const int64_t k = xv.size(-1), rows = xv.numel() / k;
  Tensor y(xv.shape());
  const float* xp = xv.data();
  const float* mp = mask.defined() ? mask.data() : nullptr;
  float* yp = y.data();
  parallel_for(rows, row_grain(k), [&](int64_t b, int64_t e) {
    for (int64_t r = b; r < e; ++r)
      softmax_row_forward(yp + r * k, xp + r * k, mp ? mp + r * k : nullptr, k, false);
  });
  // Backward: dx = p ⊙ (dy − Σ_j dy_j p_j); masked entries have p = 0 so get 0.
  return make_result("softmax", y, {x}, [y, k, rows](const Tensor& dy, GradInputs& in) {
    float* dx = in.grad_or_null(0);
    if (!dx) return;
    const float* p = y.data();
    const float* g = dy.data();
    parallel_for(rows, row_grain(k), [&](int64_t b, int64_t e) {
      for (int64_t r = b; r < e; ++r) {
        const float* pr = p + r * k;
        const float* gr = g + r * k;
        float dot = 0.f;
        for (int64_t j = 0; j < k; ++j) dot += gr[j] * pr[j];
        float* dr = dx + r * k;
        for (int64_t j = 0; j < k; ++j) dr[j] += pr[j] * (gr[j] - dot);
      }
    });
  });
}

Var log_softmax(const Var& x, const Tensor& mask) {
  check_mask("log_softmax", x.value(), mask);
  const Tensor& xv = x.value();
  const int64_t k = xv.size(-1), rows = xv.numel() / k;
  Tensor y(xv.shape());
  const float* xp = xv.data();
  const float* mp = mask.defined() ? mask.data() : nullptr;
  float* yp = y.data();
  parallel_for(rows, row_grain(k), [&](int64_t b, int64_t e) {
    for (int64_t r = b; r < e; ++r)
      softmax_row_forward(yp + r * k, xp + r * k, mp ? mp + r * k : nullptr, k, true);
  });
  // Backward over kept entries: dx = dy − p · Σ_kept dy, with p = exp(y).
  // Masked entries (and all-masked rows) get no gradient.
  return make_result("log_softmax", y, {x}, [y, mask, k, rows](const Tensor& dy, GradInputs& in) {
    float* dx = in.grad_or_null(0);
    if (!dx) return;
    const float* ly = y.data();
    const float* g = dy.data();
    const float* m = mask.defined() ? mask.data() : nullptr;
    parallel_for(rows, row_grain(k), [&](int64_t b, int64_t e) {
      for (int64_t r = b; r < e; ++r) {
        const float* lr = ly + r * k;
        const float* gr = g + r * k;
        const float* mr = m ? m + r * k : nullptr;
        float* dr = dx + r * k;
        float sum = 0.f;
        bool any = false;
        for (int64_t j = 0; j < k; ++j)
          if (!mr || mr[j] != 0.f) {
            sum += gr[j];
            any = true;
          }
        if (!any) continue;
        for (int64_t j = 0; j < k; ++j)
          if (!mr || mr[j] != 0.f) dr[j] += gr[j] - std::exp(lr[j]) * sum;
      }
    });
  });
}

}  // namespace caslayout
