#include "core/ops/shape_ops.h"

#include <array>
#include <cstring>

#include "core/error.h"

namespace caslayout {

namespace {

// Every op here works on shapes left-padded to 4 dims, so one loop nest covers
// every rank; a padded dim has size 1 and stride 0.
using Dims4 = std::array<int64_t, kMaxDims>;

Dims4 padded(const Shape& s) {
  Dims4 d{1, 1, 1, 1};
  const int off = kMaxDims - s.ndim();
  for (int i = 0; i < s.ndim(); ++i) d[static_cast<size_t>(off + i)] = s[i];
  return d;
}

Dims4 contiguous_strides(const Dims4& size) {
  Dims4 st{};
  int64_t acc = 1;
  for (int i = kMaxDims - 1; i >= 0; --i) {
    st[static_cast<size_t>(i)] = size[static_cast<size_t>(i)] == 1 ? 0 : acc;
    acc *= size[static_cast<size_t>(i)];
  }
  return st;
}

// Calls f(i, flat) for each multi-index i of `size` in row-major order.
template <typename F>
void for_each4(const Dims4& size, F&& f) {
  Dims4 i{};
  int64_t flat = 0;
  for (i[0] = 0; i[0] < size[0]; ++i[0])
    for (i[1] = 0; i[1] < size[1]; ++i[1])
      for (i[2] = 0; i[2] < size[2]; ++i[2])
        for (i[3] = 0; i[3] < size[3]; ++i[3]) f(i, flat++);
}

int64_t dot4(const Dims4& i, const Dims4& st) {
  return i[0] * st[0] + i[1] * st[1] + i[2] * st[2] + i[3] * st[3];
}

int norm_dim(int dim, int ndim, const char* op) {
  const int d = dim < 0 ? dim + ndim : dim;
  CL_CHECK(d >= 0 && d < ndim, op, ": dim ", dim, " out of range for ", ndim, " dims");
  return d;
}

// Right-aligned broadcast of two shapes (dims equal or 1).
Shape broadcast2(const Shape& a, const Shape& b, const char* op) {
  const int nd = std::max(a.ndim(), b.ndim());
  Shape out;
  for (int i = 0; i < nd; ++i) {
    const int ia = i - (nd - a.ndim()), ib = i - (nd - b.ndim());
    const int64_t da = ia >= 0 ? a[ia] : 1, db = ib >= 0 ? b[ib] : 1;
    CL_CHECK(da == db || da == 1 || db == 1, op, ": cannot broadcast ", a.str(), " with ", b.str());
    out.push_back(da == 1 ? db : da);
  }
  return out;
}

// Strides reading an operand of shape s at the indices of the (padded) output.
Dims4 broadcast_strides(const Shape& s, const Shape& out, const char* op) {
  CL_CHECK(s.ndim() <= out.ndim(), op, ": ", s.str(), " has more dims than ", out.str());
  const Dims4 ps = padded(s), po = padded(out);
  Dims4 st = contiguous_strides(ps);
  for (int i = 0; i < kMaxDims; ++i) {
    const size_t u = static_cast<size_t>(i);
    CL_CHECK(ps[u] == po[u] || ps[u] == 1, op, ": cannot broadcast ", s.str(), " to ", out.str());
    if (ps[u] == 1) st[u] = 0;
  }
  return st;
}

// (outer, S, inner) factorisation of a shape around `dim`.
struct Split3 {
  int64_t outer, s, inner;
};
Split3 split3(const Shape& s, int dim) { return {s.prod(0, dim), s[dim], s.prod(dim + 1, s.ndim())}; }

// Copies rows [begin, begin+len) of the middle dim of src (outer, S, inner) into
// dst (outer, L, inner) at [dbegin, dbegin+len), adding when `add` is set.
void copy_band(float* dst, int64_t dst_s, int64_t dbegin, const float* src, int64_t src_s, int64_t sbegin,
               int64_t len, int64_t outer, int64_t inner, bool add) {
  const int64_t n = len * inner;
  for (int64_t o = 0; o < outer; ++o) {
    float* d = dst + (o * dst_s + dbegin) * inner;
    const float* s = src + (o * src_s + sbegin) * inner;
    if (add) {
      for (int64_t i = 0; i < n; ++i) d[i] += s[i];
    } else if (n) {
      std::memcpy(d, s, static_cast<size_t>(n) * sizeof(float));
    }
  }
}

// Checks a gather/scatter index against the tensor it addresses.
void check_index(const char* op, const IndexTensor& index, const Shape& x, int dim) {
  CL_CHECK(index.ndim() == x.ndim(), op, ": index ", index.shape.str(), " and tensor ", x.str(),
           " differ in rank");
  for (int d = 0; d < x.ndim(); ++d)
    if (d != dim)
      CL_CHECK(index.shape[d] <= x[d], op, ": index ", index.shape.str(), " exceeds ", x.str(),
               " in dim ", d);
  const int64_t s = x[dim];
  for (int64_t i = 0; i < index.numel(); ++i)
    CL_CHECK(index[i] >= 0 && index[i] < s, op, ": index ", index[i], " at ", i, " outside [0, ", s,
             ")");
}

// Offset into x (shape xs) of the index position `i` (in index's padded layout),
// with the `dim` coordinate (padded position pd) replaced by `v`.
int64_t redirected(const Dims4& i, const Dims4& xst, size_t pd, int32_t v) {
  Dims4 j = i;
  j[pd] = v;
  return dot4(j, xst);
}

}  // namespace

Var reshape(const Var& x, const Shape& shape) {
  CL_CHECK(shape.numel() == x.numel(), "reshape: ", x.shape().str(), " to ", shape.str());
  const int64_t n = x.numel();
  return make_result("reshape", x.value().view(shape), {x}, [n](const Tensor& dy, GradInputs& in) {
    float* dx = in.grad_or_null(0);
    if (dx) VecMap(dx, n) += dy.vec();
  });
}

Var permute(const Var& x, const std::vector<int>& perm) {
  const Shape& xs = x.shape();
  const int nd = xs.ndim();
  CL_CHECK(static_cast<int>(perm.size()) == nd, "permute: ", perm.size(), " axes for ", xs.str());
  std::array<bool, kMaxDims> seen{};
  Shape out_shape;
  for (int p : perm) {
    CL_CHECK(p >= 0 && p < nd && !seen[static_cast<size_t>(p)], "permute: not a permutation of ", nd,
             " dims");
    seen[static_cast<size_t>(p)] = true;
    out_shape.push_back(xs[p]);
  }
  // Strides of x in the order of the output's dims (padded).
  const Dims4 xst_raw = contiguous_strides(padded(xs));
  Dims4 st{0, 0, 0, 0};
  const int off = kMaxDims - nd;
  for (int d = 0; d < nd; ++d)
    st[static_cast<size_t>(off + d)] = xst_raw[static_cast<size_t>(off + perm[static_cast<size_t>(d)])];
  const Dims4 osz = padded(out_shape);
  Tensor y(out_shape);
  const float* xp = x.value().data();
  float* yp = y.data();
  for_each4(osz, [&](const Dims4& i, int64_t flat) { yp[flat] = xp[dot4(i, st)]; });
  return make_result("permute", y, {x}, [osz, st](const Tensor& dy, GradInputs& in) {
    float* dx = in.grad_or_null(0);
    if (!dx) return;
    const float* g = dy.data();
    for_each4(osz, [&](const Dims4& i, int64_t flat) { dx[dot4(i, st)] += g[flat]; });
  });
}

Var transpose(const Var& x, int d0, int d1) {
  const int nd = x.shape().ndim();
  d0 = norm_dim(d0, nd, "transpose");
  d1 = norm_dim(d1, nd, "transpose");
  std::vector<int> perm(static_cast<size_t>(nd));
  for (int i = 0; i < nd; ++i) perm[static_cast<size_t>(i)] = i;
  std::swap(perm[static_cast<size_t>(d0)], perm[static_cast<size_t>(d1)]);
  return permute(x, perm);
}

Var concat(const std::vector<Var>& xs, int dim) {
  CL_CHECK(!xs.empty(), "concat: no inputs");
  const Shape& s0 = xs[0].shape();
  dim = norm_dim(dim, s0.ndim(), "concat");
  Shape out_shape = s0;
  int64_t total = 0;
  std::vector<int64_t> sizes;
  for (const Var& v : xs) {
    const Shape& s = v.shape();
    bool ok = s.ndim() == s0.ndim();
    for (int d = 0; ok && d < s.ndim(); ++d) ok = d == dim || s[d] == s0[d];
    CL_CHECK(ok, "concat along dim ", dim, ": ", s.str(), " does not match ", s0.str());
    sizes.push_back(s[dim]);
    total += s[dim];
  }
  out_shape.at(dim) = total;
  const Split3 f = split3(out_shape, dim);
  Tensor y(out_shape);
  int64_t at = 0;
  for (size_t i = 0; i < xs.size(); ++i) {
    copy_band(y.data(), total, at, xs[i].value().data(), sizes[i], 0, sizes[i], f.outer, f.inner, false);
    at += sizes[i];
  }
  return make_result("concat", y, xs, [sizes, f, total](const Tensor& dy, GradInputs& in) {
    int64_t start = 0;
    for (size_t i = 0; i < sizes.size(); ++i) {
      if (float* dx = in.grad_or_null(static_cast<int>(i)))
        copy_band(dx, sizes[i], 0, dy.data(), total, start, sizes[i], f.outer, f.inner, true);
      start += sizes[i];
    }
  });
}

Var slice(const Var& x, int dim, int64_t begin, int64_t end) {
  const Shape& xs = x.shape();
  dim = norm_dim(dim, xs.ndim(), "slice");
  CL_CHECK(0 <= begin && begin <= end && end <= xs[dim], "slice: [", begin, ", ", end, ") of dim ", dim,
           " in ", xs.str());
  Shape out_shape = xs;
  out_shape.at(dim) = end - begin;
  const Split3 f = split3(xs, dim);
  const int64_t len = end - begin;
  Tensor y(out_shape);
  copy_band(y.data(), len, 0, x.value().data(), f.s, begin, len, f.outer, f.inner, false);
  return make_result("slice", y, {x}, [f, begin, len](const Tensor& dy, GradInputs& in) {
    float* dx = in.grad_or_null(0);
    if (dx) copy_band(dx, f.s, begin, dy.data(), len, 0, len, f.outer, f.inner, true);
  });
}

std::vector<Var> split(const Var& x, const std::vector<int64_t>& sizes, int dim) {
  dim = norm_dim(dim, x.shape().ndim(), "split");
  int64_t total = 0;
  for (int64_t s : sizes) {
    CL_CHECK(s >= 0, "split: negative size ", s);
    total += s;
  }
  CL_CHECK(total == x.shape()[dim], "split: sizes add up to ", total, ", dim ", dim, " of ",
           x.shape().str(), " has ", x.shape()[dim]);
  std::vector<Var> out;
  int64_t at = 0;
  for (int64_t s : sizes) {
    out.push_back(slice(x, dim, at, at + s));
    at += s;
  }
  return out;
}

Var gather(const Var& x, int dim, const IndexTensor& index) {
  const Shape& xs = x.shape();
  dim = norm_dim(dim, xs.ndim(), "gather");
  check_index("gather", index, xs, dim);
  const Dims4 isz = padded(index.shape);
  const Dims4 xst = contiguous_strides(padded(xs));
  const size_t pd = static_cast<size_t>(kMaxDims - xs.ndim() + dim);
  Tensor y(index.shape);
  const float* xp = x.value().data();
  float* yp = y.data();
  for_each4(isz, [&](const Dims4& i, int64_t flat) { yp[flat] = xp[redirected(i, xst, pd, index[flat])]; });
  return make_result("gather", y, {x}, [index, isz, xst, pd](const Tensor& dy, GradInputs& in) {
    float* dx = in.grad_or_null(0);
    if (!dx) return;
    const float* g = dy.data();
    for_each4(isz, [&](const Dims4& i, int64_t flat) { dx[redirected(i, xst, pd, index[flat])] += g[flat]; });
  });
}

Var index_select(const Var& x, int dim, const IndexTensor& indices) {
  const Shape& xs = x.shape();
  dim = norm_dim(dim, xs.ndim(), "index_select");
  CL_CHECK(indices.ndim() == 1, "index_select: indices must be 1-D, got ", indices.shape.str());
  const Split3 f = split3(xs, dim);
  const int64_t len = indices.numel();
  for (int64_t j = 0; j < len; ++j)
    CL_CHECK(indices[j] >= 0 && indices[j] < f.s, "index_select: index ", indices[j], " at ", j,
             " outside [0, ", f.s, ")");
  Shape out_shape = xs;
  out_shape.at(dim) = len;
  Tensor y(out_shape);
  const float* xp = x.value().data();
  for (int64_t j = 0; j < len; ++j)
    copy_band(y.data(), len, j, xp, f.s, indices[j], 1, f.outer, f.inner, false);
  return make_result("index_select", y, {x}, [indices, f, len](const Tensor& dy, GradInputs& in) {
    float* dx = in.grad_or_null(0);
    if (!dx) return;
    for (int64_t j = 0; j < len; ++j)
      copy_band(dx, f.s, indices[j], dy.data(), len, j, 1, f.outer, f.inner, true);
  });
}

Var scatter_add(const Var& base, int dim, const IndexTensor& index, const Var& src) {
  const Shape& bs = base.shape();
  dim = norm_dim(dim, bs.ndim(), "scatter_add");
  CL_CHECK(index.shape == src.shape(), "scatter_add: index ", index.shape.str(), " vs src ",
           src.shape().str());
  check_index("scatter_add", index, bs, dim);
  const Dims4 isz = padded(index.shape);
  const Dims4 bst = contiguous_strides(padded(bs));
  const size_t pd = static_cast<size_t>(kMaxDims - bs.ndim() + dim);
  Tensor y = base.value().clone();
  const float* sp = src.value().data();
  float* yp = y.data();
  for_each4(isz, [&](const Dims4& i, int64_t flat) { yp[redirected(i, bst, pd, index[flat])] += sp[flat]; });
  const int64_t n = y.numel();
  return make_result("scatter_add", y, {base, src}, [index, isz, bst, pd, n](const Tensor& dy, GradInputs& in) {
    if (float* db = in.grad_or_null(0)) VecMap(db, n) += dy.vec();
    float* ds = in.grad_or_null(1);
    if (!ds) return;
    const float* g = dy.data();
    for_each4(isz, [&](const Dims4& i, int64_t flat) { ds[flat] += g[redirected(i, bst, pd, index[flat])]; });
  });
}

Var masked_fill(const Var& x, const Tensor& mask, float value) {
  const Shape& xs = x.shape();
  const Dims4 mst = broadcast_strides(mask.shape(), xs, "masked_fill");
  const Dims4 sz = padded(xs);
  Tensor y(xs);
  const float* xp = x.value().data();
  const float* mp = mask.data();
  float* yp = y.data();
  for_each4(sz, [&](const Dims4& i, int64_t flat) { yp[flat] = mp[dot4(i, mst)] != 0.f ? value : xp[flat]; });
  Tensor ms = mask;
  return make_result("masked_fill", y, {x}, [ms, mst, sz](const Tensor& dy, GradInputs& in) {
    float* dx = in.grad_or_null(0);
    if (!dx) return;
    const float* g = dy.data();
    const float* m = ms.data();
    for_each4(sz, [&](const Dims4& i, int64_t flat) {
      if (m[dot4(i, mst)] == 0.f) dx[flat] += g[flat];
    });
  });
}

Var where(const Tensor& cond, const Var& a, const Var& b) {
  const Shape out_shape = broadcast2(broadcast2(cond.shape(), a.shape(), "where"), b.shape(), "where");
  const Dims4 cst = broadcast_strides(cond.shape(), out_shape, "where");
  const Dims4 ast = broadcast_strides(a.shape(), out_shape, "where");
  const Dims4 bst = broadcast_strides(b.shape(), out_shape, "where");
  const Dims4 sz = padded(out_shape);
  Tensor y(out_shape);
  const float* cp = cond.data();
  const float* ap = a.value().data();
  const float* bp = b.value().data();
  float* yp = y.data();
  for_each4(sz, [&](const Dims4& i, int64_t flat) {
    yp[flat] = cp[dot4(i, cst)] != 0.f ? ap[dot4(i, ast)] : bp[dot4(i, bst)];
  });
  Tensor cs = cond;
  return make_result("where", y, {a, b}, [cs, cst, ast, bst, sz](const Tensor& dy, GradInputs& in) {
    float* da = in.grad_or_null(0);
    float* db = in.grad_or_null(1);
    const float* g = dy.data();
    const float* c = cs.data();
    for_each4(sz, [&](const Dims4& i, int64_t flat) {
      if (c[dot4(i, cst)] != 0.f) {
        if (da) da[dot4(i, ast)] += g[flat];
      } else if (db) {
        db[dot4(i, bst)] += g[flat];
      }
    });
  });
}

}  // namespace caslayout
