// The blocking loops of the per-ISA GEMM kernels, written once for every level:
// gemm_kernels_avx2.cpp and gemm_kernels_avx512.cpp each define their register
// kernels and packing routines as a traits struct and include this file INSIDE
// their anonymous namespace. Every function below is then a template instantiated
// in that translation unit only, compiled for its ISA, with internal linkage: no
// weak symbol another TU could pick up (gemm_kernels_isa.h says why that matters;
// `nm -C` on the ISA objects must show no W/V symbols). For the same reason this
// file includes nothing and uses no std templates.
//
// No include guard: it is meant to be included once per ISA file, inside a namespace.
//
// The traits struct I provides:
//   kMr, kNr            register tile of the packed path (rows of A × columns of B)
//   kKc, kMc            K chunk and rows of A packed at once
//   kPackSlack          floats the packed A block needs past its end (stores that overrun a narrow tile)
//   kIw, kJr            small-M path: rows of A per packed chunk, rows of B per register tile
//   kSmallMaxM, kSmallMaxMK   x·Wᵀ with at most this many rows (and M·K floats) takes the small-M path
//   kDotMaxM            rows handed to the dot-product kernel (all of a tiny M, or a short tail)
//   kDotRows, kDotCols  tile of the dot-product kernel (rows of A × rows of B)
//   column_block(N)     columns of B packed per K chunk
//   kernel_nn(mr, kl, Ap, Bp, alpha, beta, C, ldc, w, bias)          packed mr × w tile, w ≤ kNr
//   kernel_tb(jr, rows, K, At, B, ldb, alpha, beta, C, ldc, bias)    small-M tile: rows of A × jr rows of B
//   kernel_dot(mr, nr, K, A, lda, B, ldb, alpha, beta, C, ldc, bias) dot-product tile
//   pack_panel / pack_panel_trans(dst, B, ldb, j0, w, k0, kl)        kl × kNr panel of op(B)
//   pack_rows_t(dst, dst_ld, src, lda, rows, width, kl)              rows of A, k-major
//   pack_at(At, A, lda, rows, K)                                     one kIw-row chunk of xᵀ
//   fma_loop(iterations)                                             the register-only FMA peak loop

inline int64_t min64(int64_t a, int64_t b) { return a < b ? a : b; }
inline int64_t max64(int64_t a, int64_t b) { return a > b ? a : b; }

// ---- small M, B transposed --------------------------------------------------

// Rows of A that gemm_small_tb hands to the dot-product kernel: all of a tiny M,
// or the few rows past the last full chunk (M = kIw + 1: one), which would waste
// most of a chunk.
template <class I>
int64_t dot_rows(int64_t M) {
  const int64_t rem = M % I::kIw;
  if (M <= I::kDotMaxM) return M;
  return (M > I::kIw && rem > 0 && rem <= I::kDotMaxM) ? rem : 0;
}

template <class I>
int64_t small_tb_scratch(int64_t M, int64_t K) {
  return (M - dot_rows<I>(M) + I::kIw - 1) / I::kIw * I::kIw * K;
}

template <class I>
void gemm_dot_tb(int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda, const float* B,
                 int64_t ldb, float beta, float* C, int64_t ldc, const float* bias) {
  // Outer loop over blocks of kDotCols rows of B: each block is read from memory
  // once and reused from L1 by all of A's row tiles (A itself, M×K, stays in L1/L2).
  for (int64_t j0 = 0; j0 < N; j0 += I::kDotCols) {
    const int nr = static_cast<int>(min64(I::kDotCols, N - j0));
    const float* bj = B + j0 * ldb;
    const float* biasj = bias ? bias + j0 : nullptr;
    for (int64_t i0 = 0; i0 < M; i0 += I::kDotRows) {
      const int mr = static_cast<int>(min64(I::kDotRows, M - i0));
      I::kernel_dot(mr, nr, K, A + i0 * lda, lda, bj, ldb, alpha, beta, C + i0 * ldc + j0, ldc, biasj);
    }
  }
}

// x·Wᵀ as Cᵀ = W·xᵀ: W (N×K, row-major) is the broadcast operand, read in place
// row by row and streamed from memory once; only xᵀ (K × kIw per chunk) is
// packed. scratch: small_tb_scratch(M, K) floats.
template <class I>
void gemm_small_tb(int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda, const float* B,
                   int64_t ldb, float beta, float* C, int64_t ldc, const float* bias, float* scratch) {
  const int64_t m0 = M - dot_rows<I>(M);
  if (m0 < M) gemm_dot_tb<I>(M - m0, N, K, alpha, A + m0 * lda, lda, B, ldb, beta, C + m0 * ldc, ldc, bias);
  if (m0 == 0) return;
  M = m0;
  const int64_t chunks = (M + I::kIw - 1) / I::kIw;
  float* at = scratch;
  for (int64_t c = 0; c < chunks; ++c)
    I::pack_at(at + c * K * I::kIw, A + c * I::kIw * lda, lda, static_cast<int>(min64(I::kIw, M - c * I::kIw)), K);
  // kJr rows of B at a time (kJr KiB at K = 256), reused from L1 by every chunk of A.
  for (int64_t j0 = 0; j0 < N; j0 += I::kJr) {
    const int jr = static_cast<int>(min64(I::kJr, N - j0));
    for (int64_t c = 0; c < chunks; ++c) {
      const int rows = static_cast<int>(min64(I::kIw, M - c * I::kIw));
      I::kernel_tb(jr, rows, K, at + c * K * I::kIw, B + j0 * ldb, ldb, alpha, beta, C + c * I::kIw * ldc + j0,
                   ldc, bias ? bias + j0 : nullptr);
    }
  }
}

template <class I>
bool takes_small_path(bool trans_a, bool trans_b, int64_t M, int64_t K) {
  return !trans_a && trans_b && M <= I::kSmallMaxM && M * K <= I::kSmallMaxMK;
}

// ---- packed path (Goto-style) -------------------------------------------------

template <class I>
int64_t gemm_scratch(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K) {
  if (takes_small_path<I>(trans_a, trans_b, M, K)) return small_tb_scratch<I>(M, K);
  return I::kKc * I::column_block(N) + I::kKc * I::kMc + I::kPackSlack;
}

// dst (kl × mr, k-major) = op(A) rows [0, mr) of one tile, op(A)(i, k) = src[i·a_rs + k·a_ks].
template <class I>
void pack_a_tile(float* dst, const float* src, int64_t a_rs, int64_t a_ks, int mr, int64_t kl) {
  if (a_rs == 1) {
    for (int64_t k = 0; k < kl; ++k)
      for (int i = 0; i < mr; ++i) dst[k * mr + i] = src[k * a_ks + i];
  } else {
    I::pack_rows_t(dst, mr, src, a_rs, mr, mr, kl);
  }
}

// B is packed per kKc-deep K chunk into panels of kNr columns, A into kMr-row
// tiles of kMc-row blocks, and the register kernel runs every tile × panel.
// scratch: gemm_scratch(...) floats (the packed B chunk, then the packed A block
// and its slack).
template <class I>
void gemm(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda,
          const float* B, int64_t ldb, float beta, float* C, int64_t ldc, const float* bias, float* scratch) {
  if (takes_small_path<I>(trans_a, trans_b, M, K)) {
    gemm_small_tb<I>(M, N, K, alpha, A, lda, B, ldb, beta, C, ldc, bias, scratch);
    return;
  }
  constexpr int64_t kMr = I::kMr, kNr = I::kNr, kKc = I::kKc, kMc = I::kMc;
  // op(A)(i, k) = A[i·a_rs + k·a_ks]
  const int64_t a_rs = trans_a ? 1 : lda, a_ks = trans_a ? lda : 1;
  const int64_t nc = I::column_block(N);
  float* bp = scratch;
  float* ap = scratch + kKc * nc;  // 64-byte aligned: kKc · nc is a multiple of 16
  for (int64_t j0 = 0; j0 < N; j0 += nc) {
    const int64_t nw = min64(nc, N - j0);
    const int64_t panels = (nw + kNr - 1) / kNr;
    for (int64_t k0 = 0; k0 < K; k0 += kKc) {
      const int64_t kl = min64(kKc, K - k0);
      const float bk = k0 == 0 ? beta : 1.f;
      for (int64_t p = 0; p < panels; ++p) {
        const int64_t w = min64(kNr, nw - p * kNr);
        if (trans_b) I::pack_panel_trans(bp + p * kl * kNr, B, ldb, j0 + p * kNr, w, k0, kl);
        else I::pack_panel(bp + p * kl * kNr, B, ldb, j0 + p * kNr, w, k0, kl);
      }
      for (int64_t i0 = 0; i0 < M; i0 += kMc) {
        const int64_t mw = min64(kMc, M - i0);
        for (int64_t t = 0; t < mw; t += kMr)
          pack_a_tile<I>(ap + t * kl, A + (i0 + t) * a_rs + k0 * a_ks, a_rs, a_ks,
                         static_cast<int>(min64(kMr, mw - t)), kl);
        for (int64_t p = 0; p < panels; ++p) {
          const int w = static_cast<int>(min64(kNr, nw - p * kNr));
          const float* bpp = bp + p * kl * kNr;
          for (int64_t t = 0; t < mw; t += kMr) {
            const int mr = static_cast<int>(min64(kMr, mw - t));
            I::kernel_nn(mr, kl, ap + t * kl, bpp, alpha, bk, C + (i0 + t) * ldc + j0 + p * kNr, ldc, w,
                         bias && k0 == 0 ? bias + j0 + p * kNr : nullptr);
          }
        }
      }
    }
  }
}

// The level's table (gemm_kernels_isa.h): constant data, no code runs to build it.
template <class I>
constexpr Table make_table(const char* name) {
  return Table{name,          I::kMr,           I::kNr,           gemm_scratch<I>, gemm<I>,
               small_tb_scratch<I>, gemm_small_tb<I>, gemm_dot_tb<I>, I::fma_loop};
}
