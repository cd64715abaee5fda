#include "core/ops/matmul.h"

#include "core/error.h"
#include "core/parallel.h"

namespace caslayout {

Var matmul(const Var& a, const Var& b, bool trans_a, bool trans_b) {
  CL_CHECK(a.value().ndim() == 2 && b.value().ndim() == 2, "matmul: needs 2-D operands, got ",
           a.shape().str(), " and ", b.shape().str());
  const int64_t M = trans_a ? a.size(1) : a.size(0), K = trans_a ? a.size(0) : a.size(1);
  const int64_t Kb = trans_b ? b.size(1) : b.size(0), N = trans_b ? b.size(0) : b.size(1);
  CL_CHECK(K == Kb, "matmul: inner dims differ: ", a.shape().str(), (trans_a ? "^T" : ""), " x ",
           b.shape().str(), (trans_b ? "^T" : ""));
  Tensor y({M, N});
  const int64_t lda = a.size(1), ldb = b.size(1);
  gemm(trans_a, trans_b, M, N, K, 1.f, a.value().data(), lda, b.value().data(), ldb, 0.f, y.data(), N);
  Tensor av = a.value(), bv = b.value();
  return make_result("matmul", y, {a, b},
                     [av, bv, trans_a, trans_b, M, N, K, lda, ldb](const Tensor& dy, GradInputs& in) {
    // C = op(A) op(B): d op(A) = dC op(B)^T, d op(B) = op(A)^T dC.
    if (float* da = in.grad_or_null(0)) {
      if (!trans_a) gemm(false, !trans_b, M, K, N, 1.f, dy.data(), N, bv.data(), ldb, 1.f, da, lda);
      else gemm(trans_b, true, K, M, N, 1.f, bv.data(), ldb, dy.data(), N, 1.f, da, lda);
    }
    if (float* db = in.grad_or_null(1)) {
      if (!trans_b) gemm(!trans_a, false, K, N, M, 1.f, av.data(), lda, dy.data(), N, 1.f, db, ldb);
      else gemm(true, trans_a, N, K, M, 1.f, dy.data(), N, av.data(), lda, 1.f, db, ldb);
    }
  });
}

Var bmm(const Var& a, const Var& b, bool trans_a, bool trans_b) {
  const Shape &sa = a.shape(), &sb = b.shape();
  CL_CHECK(sa.ndim() >= 2 && sa.ndim() == sb.ndim(), "bmm: operands ", sa.str(), " and ", sb.str());
  for (int i = 0; i < sa.ndim() - 2; ++i)
    CL_CHECK(sa[i] == sb[i], "bmm: batch dims differ: ", sa.str(), " vs ", sb.str());
  const int64_t batch = sa.prod(0, sa.ndim() - 2);
  const int64_t ra = sa[-2], ca = sa[-1], rb = sb[-2], cb = sb[-1];
  const int64_t M = trans_a ? ca : ra, K = trans_a ? ra : ca;
  const int64_t Kb = trans_b ? cb : rb, N = trans_b ? rb : cb;
  CL_CHECK(K == Kb, "bmm: inner dims differ: ", sa.str(), " x ", sb.str());
  Shape so = sa;
  so.at(-2) = M;
  so.at(-1) = N;
  Tensor y(so);
  const float *pa = a.value().data(), *pb = b.value().data();
  float* py = y.data();
  // Parallel over the batch; each product single-threaded (no nested regions).
  parallel_for(batch, 2, [&](int64_t lo, int64_t hi) {
    for (int64_t i = lo; i < hi; ++i)
      gemm(trans_a, trans_b, M, N, K, 1.f, pa + i * ra * ca, ca, pb + i * rb * cb, cb, 0.f,
           py + i * M * N, N, false);
  });
  Tensor av = a.value(), bv = b.value();
  return make_result("bmm", y, {a, b},
                     [av, bv, trans_a, trans_b, batch, M, N, K, ra, ca, rb, cb](const Tensor& dy,
                                                                               GradInputs& in) {
    float* da = in.grad_or_null(0);
    float* db = in.grad_or_null(1);
    const float *pa2 = av.data(), *pb2 = bv.data(), *pdy = dy.data();
    parallel_for(batch, 2, [&](int64_t lo, int64_t hi) {
      for (int64_t i = lo; i < hi; ++i) {
        const float *A = pa2 + i * ra * ca, *B = pb2 + i * rb * cb, *G = pdy + i * M * N;
        if (da) {
          float* dA = da + i * ra * ca;
          if (!trans_a) gemm(false, !trans_b, M, K, N, 1.f, G, N, B, cb, 1.f, dA, ca, false);
          else gemm(trans_b, true, K, M, N, 1.f, B, cb, G, N, 1.f, dA, ca, false);
        }
        if (db) {
          float* dB = db + i * rb * cb;
          if (!trans_b) gemm(!trans_a, false, K, N, M, 1.f, A, ca, G, N, 1.f, dB, cb, false);
          else gemm(true, trans_a, N, K, M, 1.f, G, N, A, ca, 1.f, dB, cb, false);
        }
      }
    });
  });
}

Var linear(const Var& x, const Var& w, const Var& bias) {
  const Shape& sx = x.shape();
  CL_CHECK(w.value().ndim() == 2 && sx.ndim() >= 1 && sx.back() == w.size(1), "linear: x ", sx.str(),
           " vs weight ", w.shape().str(), " (expected (out, in) with in = last dim of x)");
  const int64_t in_f = w.size(1), out_f = w.size(0), M = x.numel() / std::max<int64_t>(in_f, 1);
  const bool has_bias = bias.defined();
  if (has_bias)
    CL_CHECK(bias.value().ndim() == 1 && bias.size(0) == out_f, "linear: bias ", bias.shape().str(),
             " for ", out_f, " outputs");
  Shape so = sx;
  so.at(-1) = out_f;
  Tensor y(so);
  // The bias is added in the GEMM's epilogue (no separate pass over y).
  gemm_bias(false, true, M, out_f, in_f, 1.f, x.value().data(), in_f, w.value().data(), in_f, 0.f, y.data(), out_f,
            has_bias ? bias.value().data() : nullptr);
  Tensor xv = x.value(), wv = w.value();
  std::vector<Var> inputs{x, w};
  if (has_bias) inputs.push_back(bias);
  return make_result("linear", y, inputs, [xv, wv, M, in_f, out_f, has_bias](const Tensor& dy,
                                                                              GradInputs& in) {
    const float* g = dy.data();
    bool fresh = false;
    if (float* dx = in.grad_for_write(0, &fresh))  // dx += dy W (= on a fresh buffer)
      gemm(false, false, M, in_f, out_f, 1.f, g, out_f, wv.data(), in_f, fresh ? 0.f : 1.f, dx, in_f);
    if (float* dw = in.grad_or_null(1))  // dW += dy^T x, split over output rows
      gemm(true, false, out_f, in_f, M, 1.f, g, out_f, xv.data(), in_f, 1.f, dw, in_f);
    if (has_bias) {
      if (float* db = in.grad_or_null(2)) {
        // Column sums, split over columns so threads never share an output.
        // Grain counts the work (rows × columns), so small batches stay serial.
        parallel_for(out_f, std::max<int64_t>(1, (int64_t{1} << 16) / std::max<int64_t>(M, 1)),
                     [&](int64_t lo, int64_t hi) {
          for (int64_t r = 0; r < M; ++r) {
            const float* row = g + r * out_f;
            for (int64_t c = lo; c < hi; ++c) db[c] += row[c];
          }
        });
      }
    }
  });
}

}  // namespace caslayout
