#include "core/ops/attention.h"

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <vector>

#include "core/allocator.h"
#include "core/error.h"
#include "core/ops/gemm_kernels.h"
#include "core/ops/simd_ops.h"
#include "core/pair_thread.h"
#include "core/parallel.h"

namespace caslayout {

namespace {

// A (rows × cols) block of a row-major buffer with leading dim `ld`: one head's
// slice of a (N, H·D) activation, or one (b, h) probability matrix.
using Stride = Eigen::OuterStride<>;
using Block = Eigen::Map<RowMatrix, 0, Stride>;
using ConstBlock = Eigen::Map<const RowMatrix, 0, Stride>;
using RowArray = Eigen::Map<Eigen::Array<float, 1, Eigen::Dynamic>>;
using ConstRowArray = Eigen::Map<const Eigen::Array<float, 1, Eigen::Dynamic>>;

struct Dims {
  int64_t b, nq, nk, h, d, dv;
  // Row strides (floats) of q, k, v: their channel counts, or those of the
  // fused projection they sit in (attention_qkv / attention_kv).
  int64_t lq = 0, lk = 0, lv = 0;
  int64_t vc() const { return h * dv; }  // channels of v and the output
};

// Masks as raw pointers: key (B, Nk) or null; attn (Nq, Nk) or (B, Nq, Nk) or
// null, with attn_bstride = 0 for the shared (Nq, Nk) form.
struct Masks {
  const float* key = nullptr;
  const float* attn = nullptr;
  int64_t attn_bstride = 0;
  bool any() const { return key || attn; }
};

// Per-thread scratch that persists across calls (OpenMP keeps its threads), so
// the per-(b, h) loops never allocate in steady state; 64-byte aligned, so that the
// softmax rows round the same wherever the heap put the buffer (core/allocator.h).
float* scratch(size_t n) {
  thread_local std::vector<float> buf;
  return aligned_floats(buf, n);
}
// A second per-thread buffer: the combined key × attention mask of one row.
float* scratch_keep(size_t n) {
  thread_local std::vector<float> buf;
  return aligned_floats(buf, n);
}

// In place on s (Nq × Nk, ld = Nk): masked softmax over each row. Disallowed
// keys end with probability exactly 0; a row with no allowed key becomes all 0
// (simd_ops_body.h has the row code, at the CPU's width in any build).
void masked_softmax_rows(float* s, const Dims& dm, const Masks& mk, int64_t b) {
  const int64_t nk = dm.nk;
  const float* km = mk.key ? mk.key + b * nk : nullptr;
  const float* am = mk.attn ? mk.attn + b * mk.attn_bstride : nullptr;
  float* both = (km && am) ? scratch_keep(static_cast<size_t>(nk)) : nullptr;
  const simd_ops::isa::Table& ops = simd_ops::table();
  for (int64_t i = 0; i < dm.nq; ++i) {
    float* r = s + i * nk;
    const float* keep = km;
    if (am) keep = am + i * nk;
    if (both) {
      RowArray(both, nk) = ConstRowArray(km, nk) * ConstRowArray(am + i * nk, nk);
      keep = both;
    }
    if (keep) ops.masked_softmax_row(r, keep, nk);
    else ops.softmax_row(r, nk);
  }
}

// The per-(b, h) products on our kernels (attention_uses_kernels()): Eigen built
// for SSE2 only (no -march=native) runs them at a quarter of the AVX-512 width.
bool default_uses_kernels() {
#if defined(__AVX2__)
  return false;
#else
  return gemm_kernels::available();
#endif
}
std::atomic<bool> g_uses_kernels{default_uses_kernels()};
// (A test may switch the kernel level to generic afterwards: Eigen then.)
bool use_kernels() { return g_uses_kernels.load(std::memory_order_relaxed) && gemm_kernels::available(); }

// Forward for one (b, h): P = softmax(Q·Kᵀ·scale) into p (Nq × Nk), O = P·V.
void attention_forward_bh(float* out, float* p, const float* q, const float* k, const float* v,
                          const Dims& dm, const Masks& mk, int64_t b, int64_t h, float scale) {
  if (use_kernels()) {
    const float* qh = q + b * dm.nq * dm.lq + h * dm.d;
    const float* kh = k + b * dm.nk * dm.lk + h * dm.d;
    const float* vh = v + b * dm.nk * dm.lv + h * dm.dv;
    gemm_kernels::gemm(false, true, dm.nq, dm.nk, dm.d, scale, qh, dm.lq, kh, dm.lk, 0.f, p, dm.nk);
    masked_softmax_rows(p, dm, mk, b);
    gemm_kernels::gemm(false, false, dm.nq, dm.dv, dm.nk, 1.f, p, dm.nk, vh, dm.lv, 0.f, out + b * dm.nq * dm.vc() + h * dm.dv,
          dm.vc());
    return;
  }
  ConstBlock qb(q + b * dm.nq * dm.lq + h * dm.d, dm.nq, dm.d, Stride(dm.lq));
  ConstBlock kb(k + b * dm.nk * dm.lk + h * dm.d, dm.nk, dm.d, Stride(dm.lk));
  ConstBlock vb(v + b * dm.nk * dm.lv + h * dm.dv, dm.nk, dm.dv, Stride(dm.lv));
  Block pb(p, dm.nq, dm.nk, Stride(dm.nk));
  Block ob(out + b * dm.nq * dm.vc() + h * dm.dv, dm.nq, dm.dv, Stride(dm.vc()));
  pb.noalias() = scale * (qb * kb.transpose());  // scalar on the left: folded into the GEMM, no temporary
  masked_softmax_rows(p, dm, mk, b);
  ob.noalias() = pb * vb;
}

// Backward for one (b, h), adding into whichever of dq, dk, dv is non-null:
//   dV += Pᵀ·dO;  dP = dO·Vᵀ;  dS = P ⊙ (dP − rowsum(dP ⊙ P));
//   dQ += scale·dS·K;  dK += scale·dSᵀ·Q.
// Masked entries have P = 0, hence dS = 0: no gradient flows through them.
void attention_backward_bh(float* dq, float* dk, float* dv, const float* dout, const float* p,
                           const float* q, const float* k, const float* v, const Dims& dm, int64_t b,
                           int64_t h, float scale) {
  const bool kern = use_kernels();
  const float* gh = dout + b * dm.nq * dm.vc() + h * dm.dv;
  ConstBlock pb(p, dm.nq, dm.nk, Stride(dm.nk));
  ConstBlock gb(gh, dm.nq, dm.dv, Stride(dm.vc()));
  if (dv && kern) {
    gemm_kernels::gemm(true, false, dm.nk, dm.dv, dm.nq, 1.f, p, dm.nk, gh, dm.vc(), 1.f, dv + b * dm.nk * dm.lv + h * dm.dv, dm.lv);
  } else if (dv) {
    Block dvb(dv + b * dm.nk * dm.lv + h * dm.dv, dm.nk, dm.dv, Stride(dm.lv));
    dvb.noalias() += pb.transpose() * gb;
  }
  if (!dq && !dk) return;
  ConstBlock vb(v + b * dm.nk * dm.lv + h * dm.dv, dm.nk, dm.dv, Stride(dm.lv));
  float* ds = scratch(static_cast<size_t>(dm.nq * dm.nk));
  Block dsb(ds, dm.nq, dm.nk, Stride(dm.nk));
  if (kern) gemm_kernels::gemm(false, true, dm.nq, dm.nk, dm.dv, 1.f, gh, dm.vc(), v + b * dm.nk * dm.lv + h * dm.dv, dm.lv, 0.f, ds, dm.nk);
  else dsb.noalias() = gb * vb.transpose();  // dP
  for (int64_t i = 0; i < dm.nq; ++i) {
    const float* pr = p + i * dm.nk;
    float* dr = ds + i * dm.nk;
    float dot = 0.f;
    for (int64_t j = 0; j < dm.nk; ++j) dot += pr[j] * dr[j];
    for (int64_t j = 0; j < dm.nk; ++j) dr[j] = pr[j] * (dr[j] - dot) * scale;
  }
  if (dq && kern) {
    gemm_kernels::gemm(false, false, dm.nq, dm.d, dm.nk, 1.f, ds, dm.nk, k + b * dm.nk * dm.lk + h * dm.d, dm.lk, 1.f,
          dq + b * dm.nq * dm.lq + h * dm.d, dm.lq);
  } else if (dq) {
    ConstBlock kb(k + b * dm.nk * dm.lk + h * dm.d, dm.nk, dm.d, Stride(dm.lk));
    Block dqb(dq + b * dm.nq * dm.lq + h * dm.d, dm.nq, dm.d, Stride(dm.lq));
    dqb.noalias() += dsb * kb;
  }
  if (dk && kern) {
    gemm_kernels::gemm(true, false, dm.nk, dm.d, dm.nq, 1.f, ds, dm.nk, q + b * dm.nq * dm.lq + h * dm.d, dm.lq, 1.f,
          dk + b * dm.nk * dm.lk + h * dm.d, dm.lk);
  } else if (dk) {
    ConstBlock qb(q + b * dm.nq * dm.lq + h * dm.d, dm.nq, dm.d, Stride(dm.lq));
    Block dkb(dk + b * dm.nk * dm.lk + h * dm.d, dm.nk, dm.d, Stride(dm.lk));
    dkb.noalias() += dsb.transpose() * qb;
  }
}

// (b, h) pairs per parallel chunk: keep a chunk above ~64k multiply-adds.
int64_t bh_grain(const Dims& dm) {
  const int64_t work = dm.nq * dm.nk * (dm.d + dm.dv);
  return std::max<int64_t>(1, 65536 / std::max<int64_t>(work, 1));
}

}  // namespace

namespace {

Masks check_masks(const Dims& dm, const Tensor& key_mask, const Tensor& attn_mask) {
  Masks mk;
  if (key_mask.defined()) {
    CL_CHECK(key_mask.shape() == (Shape{dm.b, dm.nk}), "attention: key_mask ", key_mask.shape().str(),
             ", expected ", Shape{dm.b, dm.nk}.str());
    mk.key = key_mask.data();
  }
  if (attn_mask.defined()) {
    if (attn_mask.shape() == (Shape{dm.nq, dm.nk})) {
      mk.attn_bstride = 0;
    } else {
      CL_CHECK(attn_mask.shape() == (Shape{dm.b, dm.nq, dm.nk}), "attention: attn_mask ",
               attn_mask.shape().str(), ", expected ", Shape{dm.nq, dm.nk}.str(), " or ",
               Shape{dm.b, dm.nq, dm.nk}.str());
      mk.attn_bstride = dm.nq * dm.nk;
    }
    mk.attn = attn_mask.data();
  }
  return mk;
}

// Where q, k and v live: a tensor (the Var's value, kept alive by the closure)
// and the channel offset of each inside its row. The three may share one Var
// (fused projections), so the backward writes their gradients side by side.
struct Operands {
  std::vector<Var> inputs;  // distinct Vars, in order
  int qi, ki, vi;           // index into inputs
  int64_t qoff, koff, voff; // channel offsets
};

Var attention_core(const Operands& ops, const Dims& dm, const Masks& mk) {
  const float scale = 1.f / std::sqrt(static_cast<float>(dm.d));
  const int64_t pairs = dm.b * dm.h, pn = dm.nq * dm.nk;
  Tensor out(Shape{dm.b, dm.nq, dm.vc()});
  bool any_grad = false;
  for (const Var& v : ops.inputs) any_grad = any_grad || v.requires_grad();
  const bool keep_p = grad_enabled() && any_grad;
  // With grad, P for every (b, h) is kept for the backward; without, each
  // thread reuses one Nq×Nk scratch block.
  Tensor probs = keep_p ? Tensor(Shape{dm.b, dm.h, dm.nq, dm.nk}) : Tensor();
  if (dm.nk == 0) {
    // No keys at all: like a fully masked row, the output is 0 and so are the grads.
    out.zero();
    return make_result("attention", out, ops.inputs, [](const Tensor&, GradInputs&) {});
  }
  std::vector<Tensor> vals;
  for (const Var& v : ops.inputs) vals.push_back(v.value());
  const float* qp = vals[static_cast<size_t>(ops.qi)].data() + ops.qoff;
  const float* kp = vals[static_cast<size_t>(ops.ki)].data() + ops.koff;
  const float* vp = vals[static_cast<size_t>(ops.vi)].data() + ops.voff;
  {
    float* op = out.data();
    float* pp = keep_p ? probs.data() : nullptr;
    // P is always computed in the thread's 64-byte aligned scratch and, with grad,
    // copied out afterwards: Eigen rounds a row differently depending on its
    // address (core/allocator.h), and a (b, h) block of probs starts wherever
    // i·Nq·Nk floats put it, so computing in place made the output depend on
    // whether grad was on (by 1.6e-7 in an SSE2 build).
    auto run = [&](int64_t begin, int64_t end) {
      float* local = scratch(static_cast<size_t>(pn));
      for (int64_t i = begin; i < end; ++i) {
        attention_forward_bh(op, local, qp, kp, vp, dm, mk, i / dm.h, i % dm.h, scale);
        if (pp) std::copy(local, local + pn, pp + i * pn);
      }
    };
    if (pairs >= 2 && pair_available()) {
      // Batch 1 in a SerialRegion: half of the (b, h) pairs on the helper thread
      // (core/pair_thread.h); each pair is computed alone, in its thread's own
      // aligned scratch, so the bits do not depend on the split.
      auto half = [&](int which) { which == 0 ? run(0, pairs / 2) : run(pairs / 2, pairs); };
      run_pair(half);
    } else {
      parallel_for(pairs, bh_grain(dm), run);
    }
  }
  if (!keep_p) return make_result("attention", out, ops.inputs, nullptr);

  const int qi = ops.qi, ki = ops.ki, vi = ops.vi;
  const int64_t qoff = ops.qoff, koff = ops.koff, voff = ops.voff;
  return make_result("attention", out, ops.inputs,
                     [vals, qi, ki, vi, qoff, koff, voff, probs, dm, scale](const Tensor& dy, GradInputs& in) {
                       float* gq = in.grad_or_null(qi);
                       float* gk = in.grad_or_null(ki);
                       float* gv = in.grad_or_null(vi);
                       float* dq = gq ? gq + qoff : nullptr;
                       float* dk = gk ? gk + koff : nullptr;
                       float* dv = gv ? gv + voff : nullptr;
                       const float* q = vals[static_cast<size_t>(qi)].data() + qoff;
                       const float* k = vals[static_cast<size_t>(ki)].data() + koff;
                       const float* v = vals[static_cast<size_t>(vi)].data() + voff;
                       const int64_t n = dm.b * dm.h, pn2 = dm.nq * dm.nk;
                       const float* pp = probs.data();
                       const float* g = dy.data();
                       parallel_for(n, bh_grain(dm), [&](int64_t begin, int64_t end) {
                         for (int64_t i = begin; i < end; ++i)
                           attention_backward_bh(dq, dk, dv, g, pp + i * pn2, q, k, v, dm, i / dm.h, i % dm.h,
                                                 scale);
                       });
                     });
}

}  // namespace

void set_attention_uses_kernels(bool on) { g_uses_kernels.store(on && gemm_kernels::available()); }
bool attention_uses_kernels() { return g_uses_kernels.load(); }

Var attention(const Var& q, const Var& k, const Var& v, int heads, const Tensor& key_mask,
              const Tensor& attn_mask) {
  const Tensor& qv = q.value();
  const Tensor& kv = k.value();
  const Tensor& vv = v.value();
  CL_CHECK(qv.ndim() == 3 && kv.ndim() == 3 && vv.ndim() == 3, "attention: q, k, v must be 3-D, got ",
           qv.shape().str(), ", ", kv.shape().str(), ", ", vv.shape().str());
  CL_CHECK(heads > 0, "attention: heads must be positive, got ", heads);
  Dims dm{qv.size(0), qv.size(1), kv.size(1), heads, 0, 0};
  CL_CHECK(kv.size(0) == dm.b && vv.size(0) == dm.b && vv.size(1) == dm.nk,
           "attention: batch/key dims of q ", qv.shape().str(), ", k ", kv.shape().str(), ", v ",
           vv.shape().str());
  CL_CHECK(qv.size(2) == kv.size(2), "attention: q and k channels differ: ", qv.shape().str(), " vs ",
           kv.shape().str());
  CL_CHECK(qv.size(2) % heads == 0 && vv.size(2) % heads == 0, "attention: ", heads,
           " heads do not divide channels of q ", qv.shape().str(), " / v ", vv.shape().str());
  dm.d = qv.size(2) / heads;
  dm.dv = vv.size(2) / heads;
  CL_CHECK(dm.d > 0 && dm.dv > 0, "attention: empty head dim");
  dm.lq = dm.lk = qv.size(2);
  dm.lv = vv.size(2);
  const Masks mk = check_masks(dm, key_mask, attn_mask);
  return attention_core(Operands{{q, k, v}, 0, 1, 2, 0, 0, 0}, dm, mk);
}

Var attention_qkv(const Var& qkv, int heads, const Tensor& key_mask, const Tensor& attn_mask) {
  const Tensor& t = qkv.value();
  CL_CHECK(t.ndim() == 3 && t.size(2) % 3 == 0, "attention_qkv: qkv must be (B, N, 3·C), got ", t.shape().str());
  CL_CHECK(heads > 0, "attention_qkv: heads must be positive, got ", heads);
  const int64_t c = t.size(2) / 3;
  CL_CHECK(c > 0 && c % heads == 0, "attention_qkv: ", heads, " heads do not divide ", c, " channels");
  Dims dm{t.size(0), t.size(1), t.size(1), heads, c / heads, c / heads};
  dm.lq = dm.lk = dm.lv = 3 * c;
  const Masks mk = check_masks(dm, key_mask, attn_mask);
  return attention_core(Operands{{qkv}, 0, 0, 0, 0, c, 2 * c}, dm, mk);
}

Var attention_kv(const Var& q, const Var& kv, int heads, const Tensor& key_mask, const Tensor& attn_mask) {
  const Tensor& qt = q.value();
  const Tensor& kt = kv.value();
  CL_CHECK(qt.ndim() == 3 && kt.ndim() == 3 && kt.size(0) == qt.size(0) && kt.size(2) == 2 * qt.size(2),
           "attention_kv: q ", qt.shape().str(), " and kv ", kt.shape().str(),
           " must be (B, Nq, C) and (B, Nk, 2·C)");
  CL_CHECK(heads > 0, "attention_kv: heads must be positive, got ", heads);
  const int64_t c = qt.size(2);
  CL_CHECK(c > 0 && c % heads == 0, "attention_kv: ", heads, " heads do not divide ", c, " channels");
  Dims dm{qt.size(0), qt.size(1), kt.size(1), heads, c / heads, c / heads};
  dm.lq = c;
  dm.lk = dm.lv = 2 * c;
  const Masks mk = check_masks(dm, key_mask, attn_mask);
  return attention_core(Operands{{q, kv}, 0, 1, 1, 0, 0, c}, dm, mk);
}

}  // namespace caslayout
