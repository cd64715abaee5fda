#include "core/ops/elementwise.h"

#include <cmath>

#include "core/error.h"
#include "core/ops/simd_ops.h"
#include "core/parallel.h"

namespace caslayout {

namespace {

constexpr int64_t kGrain = 1 << 15;  // elements below which a loop stays serial

// Dims right-aligned to 4, with element strides (0 on broadcast dims).
struct Bcast {
  int64_t dims[4];
  int64_t sa[4], sb[4];
};

Bcast make_bcast(const Shape& out, const Shape& a, const Shape& b) {
  Bcast bc{};
  int64_t stride_a = 1, stride_b = 1;
  for (int i = 3; i >= 0; --i) {
    int k = i - (4 - out.ndim());
    bc.dims[i] = k >= 0 ? out[k] : 1;
    int ka = i - (4 - a.ndim()), kb = i - (4 - b.ndim());
    int64_t da = ka >= 0 ? a[ka] : 1, db = kb >= 0 ? b[kb] : 1;
    bc.sa[i] = (da == 1) ? 0 : stride_a;
    bc.sb[i] = (db == 1) ? 0 : stride_b;
    stride_a *= da;
    stride_b *= db;
  }
  return bc;
}

// out[i] = f(a[ia], b[ib]) over the broadcast index space.
template <typename F>
void bcast_apply(const Bcast& bc, const float* a, const float* b, float* out, F f) {
  int64_t n0 = bc.dims[0], n1 = bc.dims[1], n2 = bc.dims[2], n3 = bc.dims[3];
  parallel_for(n0 * n1, std::max<int64_t>(1, kGrain / std::max<int64_t>(1, n2 * n3)),
               [&](int64_t lo, int64_t hi) {
                 for (int64_t r = lo; r < hi; ++r) {
                   int64_t i0 = r / n1, i1 = r % n1;
                   float* o = out + r * n2 * n3;
                   for (int64_t i2 = 0; i2 < n2; ++i2) {
                     const float* pa = a + i0 * bc.sa[0] + i1 * bc.sa[1] + i2 * bc.sa[2];
                     const float* pb = b + i0 * bc.sb[0] + i1 * bc.sb[1] + i2 * bc.sb[2];
                     float* po = o + i2 * n3;
                     const int64_t s3a = bc.sa[3], s3b = bc.sb[3];
                     if (s3a == 1 && s3b == 1) {
                       for (int64_t i3 = 0; i3 < n3; ++i3) po[i3] = f(pa[i3], pb[i3]);
                     } else {
                       for (int64_t i3 = 0; i3 < n3; ++i3) po[i3] = f(pa[i3 * s3a], pb[i3 * s3b]);
                     }
                   }
                 }
               });
}

// dst (shape `to`) += reduction of src (shape `from`, a broadcast of `to`);
// with assign, dst = that reduction (dst may hold garbage).
void sum_to_add(const Tensor& src, const Shape& to, float* dst, bool assign = false) {
  const Shape& from = src.shape();
  if (from == to) {
    const float* s = src.data();
    parallel_for(src.numel(), kGrain, [&](int64_t lo, int64_t hi) {
      if (assign) std::copy(s + lo, s + hi, dst + lo);
      else for (int64_t i = lo; i < hi; ++i) dst[i] += s[i];
    });
    return;
  }
  if (assign) std::fill_n(dst, to.numel(), 0.f);
  Bcast bc = make_bcast(from, to, to);  // sa = strides of `to` inside `from`'s index space
  const float* s = src.data();
  int64_t n0 = bc.dims[0], n1 = bc.dims[1], n2 = bc.dims[2], n3 = bc.dims[3];
  // Serial and in a fixed order: deterministic, and reductions here are small
  // (bias-like gradients); hot paths have fused kernels instead.
  for (int64_t i0 = 0; i0 < n0; ++i0)
    for (int64_t i1 = 0; i1 < n1; ++i1)
      for (int64_t i2 = 0; i2 < n2; ++i2) {
        const float* ps = s + ((i0 * n1 + i1) * n2 + i2) * n3;
        float* pd = dst + i0 * bc.sa[0] + i1 * bc.sa[1] + i2 * bc.sa[2];
        if (bc.sa[3] == 1) {
          for (int64_t i3 = 0; i3 < n3; ++i3) pd[i3] += ps[i3];
        } else {
          float acc = 0;
          for (int64_t i3 = 0; i3 < n3; ++i3) acc += ps[i3];
          pd[0] += acc;
        }
      }
}

template <typename F>
Tensor map_unary(const Tensor& x, F f) {
  Tensor y(x.shape());
  const float* px = x.data();
  float* py = y.data();
  parallel_for(x.numel(), kGrain, [&](int64_t lo, int64_t hi) {
    for (int64_t i = lo; i < hi; ++i) py[i] = f(px[i]);
  });
  return y;
}

// Backward of a unary op: dx += dy * g(x, y) (dx = ... when assign).
template <typename G>
void unary_backward(const Tensor& dy, const Tensor& x, const Tensor& y, float* dx, G g, bool assign) {
  const float *pdy = dy.data(), *px = x.data(), *py = y.data();
  parallel_for(dy.numel(), kGrain, [&](int64_t lo, int64_t hi) {
    if (assign) for (int64_t i = lo; i < hi; ++i) dx[i] = pdy[i] * g(px[i], py[i]);
    else for (int64_t i = lo; i < hi; ++i) dx[i] += pdy[i] * g(px[i], py[i]);
  });
}

// A unary op whose derivative is a function of (x, y).
template <typename F, typename G>
Var unary_op(const char* name, const Var& x, F f, G g) {
  Tensor y = map_unary(x.value(), f);
  Tensor xv = x.value();
  return make_result(name, y, {x}, [xv, y, g](const Tensor& dy, GradInputs& in) {
    bool fresh = false;
    if (float* dx = in.grad_for_write(0, &fresh)) unary_backward(dy, xv, y, dx, g, fresh);
  });
}

}  // namespace

Shape broadcast_shape(const Shape& a, const Shape& b, const char* op) {
  int nd = std::max(a.ndim(), b.ndim());
  Shape out;
  for (int i = 0; i < nd; ++i) {
    int ka = i - (nd - a.ndim()), kb = i - (nd - b.ndim());
    int64_t da = ka >= 0 ? a[ka] : 1, db = kb >= 0 ? b[kb] : 1;
    CL_CHECK(da == db || da == 1 || db == 1, op, ": shapes ", a.str(), " and ", b.str(),
             " do not broadcast");
    out.push_back(da == 1 ? db : da);
  }
  return out;
}

// ---- binary arithmetic ---------------------------------------------------------

Var add(const Var& a, const Var& b) {
  Shape out = broadcast_shape(a.shape(), b.shape(), "add");
  Tensor y(out);
  bcast_apply(make_bcast(out, a.shape(), b.shape()), a.value().data(), b.value().data(), y.data(),
              [](float u, float v) { return u + v; });
  Shape sa = a.shape(), sb = b.shape();
  return make_result("add", y, {a, b}, [sa, sb](const Tensor& dy, GradInputs& in) {
    bool fresh = false;
    if (float* da = in.grad_for_write(0, &fresh)) sum_to_add(dy, sa, da, fresh);
    if (float* db = in.grad_for_write(1, &fresh)) sum_to_add(dy, sb, db, fresh);
  });
}

Var sub(const Var& a, const Var& b) {
  Shape out = broadcast_shape(a.shape(), b.shape(), "sub");
  Tensor y(out);
  bcast_apply(make_bcast(out, a.shape(), b.shape()), a.value().data(), b.value().data(), y.data(),
              [](float u, float v) { return u - v; });
  Shape sa = a.shape(), sb = b.shape();
  return make_result("sub", y, {a, b}, [sa, sb](const Tensor& dy, GradInputs& in) {
    if (float* da = in.grad_or_null(0)) sum_to_add(dy, sa, da);
    if (float* db = in.grad_or_null(1)) {
      Tensor ndy = dy.clone();
      ndy.vec() = -ndy.vec();
      sum_to_add(ndy, sb, db);
    }
  });
}

Var mul(const Var& a, const Var& b) {
  Shape out = broadcast_shape(a.shape(), b.shape(), "mul");
  Tensor y(out);
  Bcast bc = make_bcast(out, a.shape(), b.shape());
  bcast_apply(bc, a.value().data(), b.value().data(), y.data(), [](float u, float v) { return u * v; });
  Tensor av = a.value(), bv = b.value();
  return make_result("mul", y, {a, b}, [av, bv, out](const Tensor& dy, GradInputs& in) {
    if (float* da = in.grad_or_null(0)) {
      Tensor t(out);  // dy ⊙ b, then reduced to a's shape
      Bcast m = make_bcast(out, out, bv.shape());
      bcast_apply(m, dy.data(), bv.data(), t.data(), [](float g, float v) { return g * v; });
      sum_to_add(t, av.shape(), da);
    }
    if (float* db = in.grad_or_null(1)) {
      Tensor t(out);
      Bcast m = make_bcast(out, out, av.shape());
      bcast_apply(m, dy.data(), av.data(), t.data(), [](float g, float u) { return g * u; });
      sum_to_add(t, bv.shape(), db);
    }
  });
}

Var div(const Var& a, const Var& b) {
  Shape out = broadcast_shape(a.shape(), b.shape(), "div");
  Tensor y(out);
  bcast_apply(make_bcast(out, a.shape(), b.shape()), a.value().data(), b.value().data(), y.data(),
              [](float u, float v) { return u / v; });
  Tensor av = a.value(), bv = b.value();
  return make_result("div", y, {a, b}, [av, bv, y, out](const Tensor& dy, GradInputs& in) {
    if (float* da = in.grad_or_null(0)) {
      Tensor t(out);  // dy / b
      bcast_apply(make_bcast(out, out, bv.shape()), dy.data(), bv.data(), t.data(),
                  [](float g, float v) { return g / v; });
      sum_to_add(t, av.shape(), da);
    }
    if (float* db = in.grad_or_null(1)) {
      // d(a/b)/db = -y / b
      Tensor t(out);
      const float *pdy = dy.data(), *py = y.data();
      for (int64_t i = 0; i < t.numel(); ++i) t[i] = -pdy[i] * py[i];
      Tensor t2(out);
      bcast_apply(make_bcast(out, out, bv.shape()), t.data(), bv.data(), t2.data(),
                  [](float g, float v) { return g / v; });
      sum_to_add(t2, bv.shape(), db);
    }
  });
}

// ---- scalar and unary ------------------------------------------------------------

Var scale(const Var& x, float s) {
  Tensor y = map_unary(x.value(), [s](float v) { return s * v; });
  return make_result("scale", y, {x}, [s](const Tensor& dy, GradInputs& in) {
    if (float* dx = in.grad_or_null(0)) {
      const float* p = dy.data();
      parallel_for(dy.numel(), kGrain, [&](int64_t lo, int64_t hi) {
        for (int64_t i = lo; i < hi; ++i) dx[i] += s * p[i];
      });
    }
  });
}

Var add_scalar(const Var& x, float s) {
  Tensor y = map_unary(x.value(), [s](float v) { return v + s; });
  return make_result("add_scalar", y, {x}, [](const Tensor& dy, GradInputs& in) {
    if (float* dx = in.grad_or_null(0)) sum_to_add(dy, dy.shape(), dx);
  });
}

Var neg(const Var& x) { return scale(x, -1.f); }

Var square(const Var& x) {
  return unary_op("square", x, [](float v) { return v * v; }, [](float v, float) { return 2.f * v; });
}

Var exp(const Var& x) {
  return unary_op("exp", x, [](float v) { return std::exp(v); }, [](float, float y) { return y; });
}

Var log(const Var& x) {
  return unary_op("log", x, [](float v) { return std::log(v); }, [](float v, float) { return 1.f / v; });
}

Var sqrt(const Var& x) {
  return unary_op("sqrt", x, [](float v) { return std::sqrt(v); },
                  [](float, float y) { return 0.5f / y; });
}

Var tanh(const Var& x) {
  return unary_op("tanh", x, [](float v) { return std::tanh(v); },
                  [](float, float y) { return 1.f - y * y; });
}

Var sigmoid(const Var& x) {
  return unary_op("sigmoid", x, [](float v) { return 1.f / (1.f + std::exp(-v)); },
                  [](float, float y) { return y * (1.f - y); });
}

Var relu(const Var& x) {
  return unary_op("relu", x, [](float v) { return v > 0.f ? v : 0.f; },
                  [](float v, float) { return v > 0.f ? 1.f : 0.f; });
}

// GELU on Eigen's vectorised erf (scalar std::erf costs ~17 ns per element here,
// Eigen's ~0.2 ns at the same accuracy, ~4e-7); simd_ops_body.h has the loops.
Var gelu(const Var& x) {
  const Tensor& xv = x.value();
  Tensor y(xv.shape());
  const float* px = xv.data();
  float* py = y.data();
  const simd_ops::isa::Table& ops = simd_ops::table();
  parallel_for(xv.numel(), kGrain, [&](int64_t lo, int64_t hi) { ops.gelu_forward(px + lo, py + lo, hi - lo); });
  return make_result("gelu", y, {x}, [xv](const Tensor& dy, GradInputs& in) {
    bool fresh = false;
    float* dx = in.grad_for_write(0, &fresh);
    if (!dx) return;
    const float *px2 = xv.data(), *pdy = dy.data();
    const simd_ops::isa::Table& ops2 = simd_ops::table();
    parallel_for(xv.numel(), kGrain, [&](int64_t lo, int64_t hi) {
      ops2.gelu_backward(px2 + lo, pdy + lo, dx + lo, hi - lo, fresh);
    });
  });
}

Var silu(const Var& x) {
  return unary_op("silu", x, [](float v) { return v / (1.f + std::exp(-v)); },
                  [](float v, float) {
                    float s = 1.f / (1.f + std::exp(-v));
                    return s * (1.f + v * (1.f - s));
                  });
}

// ---- explicit broadcasting ------------------------------------------------------

Var broadcast_to(const Var& x, const Shape& shape) {
  Shape out = broadcast_shape(x.shape(), shape, "broadcast_to");
  CL_CHECK(out == shape, "broadcast_to: ", x.shape().str(), " cannot broadcast to ", shape.str());
  Tensor y(shape);
  Bcast bc = make_bcast(shape, x.shape(), x.shape());
  bcast_apply(bc, x.value().data(), x.value().data(), y.data(), [](float u, float) { return u; });
  Shape sx = x.shape();
  return make_result("broadcast_to", y, {x}, [sx](const Tensor& dy, GradInputs& in) {
    if (float* dx = in.grad_or_null(0)) sum_to_add(dy, sx, dx);
  });
}

Var sum_to(const Var& x, const Shape& shape) {
  Shape chk = broadcast_shape(shape, x.shape(), "sum_to");
  CL_CHECK(chk == x.shape(), "sum_to: ", x.shape().str(), " is not a broadcast of ", shape.str());
  Tensor y = Tensor::zeros(shape);
  sum_to_add(x.value(), shape, y.data());
  Shape sx = x.shape();
  return make_result("sum_to", y, {x}, [sx, shape](const Tensor& dy, GradInputs& in) {
    if (float* dx = in.grad_or_null(0)) {
      Bcast bc = make_bcast(sx, shape, shape);
      Tensor t(sx);
      bcast_apply(bc, dy.data(), dy.data(), t.data(), [](float u, float) { return u; });
      const float* pt = t.data();
      for (int64_t i = 0; i < t.numel(); ++i) dx[i] += pt[i];
    }
  });
}

}  // namespace caslayout
