#include "core/ops/matmul.h"

#include "core/error.h"
#include "core/ops/gemm_kernels.h"
#include "core/parallel.h"

namespace caslayout {

namespace {

using Stride = Eigen::OuterStride<>;
using CMap = Eigen::Map<const RowMatrix, 0, Stride>;
using MMap = Eigen::Map<RowMatrix, 0, Stride>;

// C[r0:r1, c0:c1] = alpha op(A)[r0:r1, :] op(B)[:, c0:c1] + beta C[...] [+ bias[c0:c1]
// on every row], single-threaded.
void gemm_block(bool ta, bool tb, int64_t r0, int64_t r1, int64_t c0, int64_t c1, int64_t K,
                float alpha, const float* A, int64_t lda, const float* B, int64_t ldb, float beta,
                float* C, int64_t ldc, const float* bias) {
  const int64_t m = r1 - r0, n = c1 - c0;
  if (m <= 0 || n <= 0) return;
  if (gemm_kernels::available()) {
    gemm_kernels::gemm(ta, tb, m, n, K, alpha, ta ? A + r0 : A + r0 * lda, lda, tb ? B + c0 * ldb : B + c0, ldb,
                       beta, C + r0 * ldc + c0, ldc, bias ? bias + c0 : nullptr);
    return;
  }
  MMap c(C + r0 * ldc + c0, m, n, Stride(ldc));
  if (bias) {
    // Eigen fallback: bias first, then accumulate the product onto it.
    Eigen::Map<const Eigen::RowVectorXf> bv(bias + c0, n);
    if (beta == 0.f) c.rowwise() = bv;
    else c = (beta * c).rowwise() + bv;
    beta = 1.f;
  }
  if (K == 0) {
    if (beta == 0.f) c.setZero();
    else c *= beta;
    return;
  }
  auto run = [&](const auto& a, const auto& b) {
    if (beta == 0.f) {
      c.noalias() = alpha * (a * b);
    } else {
      if (beta != 1.f) c *= beta;
      c.noalias() += alpha * (a * b);
    }
  };
  // op(A) rows r0..r1: stored rows (no transpose) or stored columns (transpose).
  if (!ta && !tb) run(CMap(A + r0 * lda, m, K, Stride(lda)), CMap(B + c0, K, n, Stride(ldb)));
  else if (!ta && tb) run(CMap(A + r0 * lda, m, K, Stride(lda)), CMap(B + c0 * ldb, n, K, Stride(ldb)).transpose());
  else if (ta && !tb) run(CMap(A + r0, K, m, Stride(lda)).transpose(), CMap(B + c0, K, n, Stride(ldb)));
  else run(CMap(A + r0, K, m, Stride(lda)).transpose(), CMap(B + c0 * ldb, n, K, Stride(ldb)).transpose());
}

}  // namespace

void gemm(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A,
          int64_t lda, const float* B, int64_t ldb, float beta, float* C, int64_t ldc,
          bool allow_threads) {
  gemm_bias(trans_a, trans_b, M, N, K, alpha, A, lda, B, ldb, beta, C, ldc, nullptr, allow_threads);
}

void gemm_bias(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A,
               int64_t lda, const float* B, int64_t ldb, float beta, float* C, int64_t ldc, const float* bias,
               bool allow_threads) {
  const int threads = allow_threads ? num_threads() : 1;
  // Below ~1 MFLOP a fork/join costs more than it saves.
  const bool split = threads > 1 && !omp_in_parallel() && 2.0 * M * N * K >= 1.0e6;
  if (!split) {
    gemm_block(trans_a, trans_b, 0, M, 0, N, K, alpha, A, lda, B, ldb, beta, C, ldc, bias);
    return;
  }
  // Split the larger output dim: each thread packs its share of one operand and
  // all of the other (rows: all of B, K×N; columns: all of A, M×K), so the
  // duplicated packing is the smaller one.
  const bool by_rows = M >= N;
  const int64_t extent = by_rows ? M : N;
  const int parts = static_cast<int>(std::min<int64_t>(threads, extent));
  // Chunk boundaries on the kernel's register tiles keep every tile whole.
  const int64_t q = by_rows ? gemm_kernels::tile_rows() : gemm_kernels::tile_cols();
#pragma omp parallel num_threads(parts)
  {
    const int64_t t = omp_get_thread_num();
    auto edge = [&](int64_t i) {
      int64_t e = extent * i / parts;
      return i == parts ? extent : std::min(extent, (e + q - 1) / q * q);
    };
    const int64_t b = edge(t), e = edge(t + 1);
    if (by_rows) gemm_block(trans_a, trans_b, b, e, 0, N, K, alpha, A, lda, B, ldb, beta, C, ldc, bias);
    else gemm_block(trans_a, trans_b, 0, M, b, e, K, alpha, A, lda, B, ldb, beta, C, ldc, bias);
  }
}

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
