#include "core/ops/reduce.h"

#include <limits>

#include "core/error.h"
#include "core/parallel.h"

namespace caslayout {

namespace {

// x viewed as (outer, n, inner) around `dim`.
struct Split3 {
  int64_t outer, n, inner;
};

Split3 split_at(const Shape& s, int& dim) {
  if (dim < 0) dim += s.ndim();
  CL_CHECK(dim >= 0 && dim < s.ndim(), "reduce: dim out of range for ", s.str());
  return {s.prod(0, dim), s[dim], s.prod(dim + 1, s.ndim())};
}

Shape reduced_shape(const Shape& s, int dim, bool keepdim) {
  Shape o;
  for (int i = 0; i < s.ndim(); ++i) {
    if (i != dim) o.push_back(s[i]);
    else if (keepdim) o.push_back(1);
  }
  if (o.ndim() == 0) o.push_back(1);
  return o;
}

// y(o, i) = scale · Σ_k x(o, k, i); dx(o, k, i) += scale · dy(o, i).
Var sum_scaled(const char* name, const Var& x, int dim, bool keepdim, bool average) {
  Split3 p = split_at(x.shape(), dim);
  const float scale = average ? 1.f / static_cast<float>(std::max<int64_t>(p.n, 1)) : 1.f;
  Tensor y = Tensor::zeros(reduced_shape(x.shape(), dim, keepdim));
  const float* px = x.value().data();
  float* py = y.data();
  parallel_for(p.outer, std::max<int64_t>(1, (1 << 15) / std::max<int64_t>(1, p.n * p.inner)),
               [&](int64_t lo, int64_t hi) {
                 for (int64_t o = lo; o < hi; ++o)
                   for (int64_t k = 0; k < p.n; ++k) {
                     const float* row = px + (o * p.n + k) * p.inner;
                     float* out = py + o * p.inner;
                     for (int64_t i = 0; i < p.inner; ++i) out[i] += row[i];
                   }
               });
  if (scale != 1.f) y.vec() *= scale;
  return make_result(name, y, {x}, [p, scale](const Tensor& dy, GradInputs& in) {
    float* dx = in.grad_or_null(0);
    if (!dx) return;
    const float* g = dy.data();
    for (int64_t o = 0; o < p.outer; ++o)
      for (int64_t k = 0; k < p.n; ++k) {
        float* row = dx + (o * p.n + k) * p.inner;
        const float* gi = g + o * p.inner;
        for (int64_t i = 0; i < p.inner; ++i) row[i] += scale * gi[i];
      }
  });
}

}  // namespace

Var sum(const Var& x, int dim, bool keepdim) { return sum_scaled("sum", x, dim, keepdim, false); }
Var mean(const Var& x, int dim, bool keepdim) { return sum_scaled("mean", x, dim, keepdim, true); }

Var max(const Var& x, int dim, bool keepdim) {
  Split3 p = split_at(x.shape(), dim);
  CL_CHECK(p.n > 0, "max over an empty dim of ", x.shape().str());
  Tensor y(reduced_shape(x.shape(), dim, keepdim));
  std::vector<int64_t> arg(static_cast<size_t>(p.outer * p.inner));
  const float* px = x.value().data();
  for (int64_t o = 0; o < p.outer; ++o)
    for (int64_t i = 0; i < p.inner; ++i) {
      float best = -std::numeric_limits<float>::infinity();
      int64_t bk = 0;
      for (int64_t k = 0; k < p.n; ++k) {
        float v = px[(o * p.n + k) * p.inner + i];
        if (v > best) best = v, bk = k;
      }
      y[o * p.inner + i] = best;
      arg[static_cast<size_t>(o * p.inner + i)] = bk;
    }
  return make_result("max", y, {x}, [p, arg](const Tensor& dy, GradInputs& in) {
    float* dx = in.grad_or_null(0);
    if (!dx) return;
    for (int64_t o = 0; o < p.outer; ++o)
      for (int64_t i = 0; i < p.inner; ++i)
        dx[(o * p.n + arg[static_cast<size_t>(o * p.inner + i)]) * p.inner + i] += dy[o * p.inner + i];
  });
}

Var sum_all(const Var& x) {
  double acc = 0;
  const float* px = x.value().data();
  for (int64_t i = 0; i < x.numel(); ++i) acc += px[i];
  Tensor y = Tensor::full({1}, static_cast<float>(acc));
  return make_result("sum_all", y, {x}, [](const Tensor& dy, GradInputs& in) {
    if (Tensor* dx = in.grad_tensor_or_null(0)) dx->vec() += dy[0];
  });
}

Var mean_all(const Var& x) {
  const float inv = 1.f / static_cast<float>(std::max<int64_t>(x.numel(), 1));
  double acc = 0;
  const float* px = x.value().data();
  for (int64_t i = 0; i < x.numel(); ++i) acc += px[i];
  Tensor y = Tensor::full({1}, static_cast<float>(acc * inv));
  return make_result("mean_all", y, {x}, [inv](const Tensor& dy, GradInputs& in) {
    if (Tensor* dx = in.grad_tensor_or_null(0)) dx->vec() += dy[0] * inv;
  });
}

}  // namespace caslayout
