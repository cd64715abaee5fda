// AVX-512 SGEMM kernels (12×32 register tile, 16-lane vectors), one level of
// core/ops/gemm_kernels.h. Compiled with -mavx512f -mavx512dq -mavx512bw
// -mavx512vl -mfma (core/CMakeLists.txt) and called only on a CPU that has them.
// gemm_kernels_isa.h says why this file uses no std templates or header-inline
// library code and keeps everything in an anonymous namespace. The blocking
// loops around the kernels below are gemm_kernels_driver.h's, shared with the
// AVX2 level; this file holds what differs: register kernels, packing, tile sizes.
#include <immintrin.h>

#include <cstdint>

#include "core/ops/gemm_kernels_isa.h"

// GCC 12's AVX-512 headers build "undefined" vectors as `__m512 __Y = __Y;`,
// which -W(maybe-)uninitialized reports once per inlined shuffle of the kernels below.
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

namespace caslayout::gemm_kernels::isa {

namespace {

#include "core/ops/gemm_kernels_driver.h"

__mmask16 tail_mask(int64_t n) { return n >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << n) - 1u); }

// ---- gemm_nn --------------------------------------------------------------------

constexpr int kMr = 12;   // rows of a register tile
constexpr int kNr = 32;   // columns of a register tile (two vectors)
constexpr int64_t kKcNn = 256;
// x·Wᵀ with at most this many rows takes gemm_small_tb (no packing of W): it
// measured 1.1-1.6x the packed path's speed for M = 16..128 and about equal at
// M = 256 (the AVX-512 figures in docs/performance.md).
constexpr int64_t kSmallMaxM = 128;
// ... as long as the packed xᵀ (M·K floats) stays within 256 KiB of L2 beside the stream of W.
constexpr int64_t kSmallMaxMK = 65536;
// Rows of A that go through the dot-product kernel instead: below ~8 rows the
// broadcast tile is load-bound on its 12 broadcasts per row of xᵀ.
constexpr int64_t kDotMaxM = 8;

// C[0:MR, 0:32] (masked by m0/m1) = alpha·Ap·Bp + beta·C [+ bias] over kl;
// Ap: kl×MR interleaved, Bp: kl×32, bias: 32 columns or null.
template <int MR>
void kernel_nn(int64_t kl, const float* Ap, const float* Bp, float alpha, float beta, float* C, int64_t ldc,
               __mmask16 m0, __mmask16 m1, const float* bias) {
  __m512 c0[MR], c1[MR];
#pragma GCC unroll 12
  for (int r = 0; r < MR; ++r) c0[r] = c1[r] = _mm512_setzero_ps();
  for (int64_t k = 0; k < kl; ++k) {
    const __m512 b0 = _mm512_load_ps(Bp + k * kNr), b1 = _mm512_load_ps(Bp + k * kNr + 16);
    const float* ak = Ap + k * MR;
#pragma GCC unroll 12
    for (int r = 0; r < MR; ++r) {
      const __m512 a = _mm512_set1_ps(ak[r]);
      c0[r] = _mm512_fmadd_ps(a, b0, c0[r]);
      c1[r] = _mm512_fmadd_ps(a, b1, c1[r]);
    }
  }
  const __m512 va = _mm512_set1_ps(alpha), vb = _mm512_set1_ps(beta);
  const __m512 bias0 = bias ? _mm512_maskz_loadu_ps(m0, bias) : _mm512_setzero_ps();
  const __m512 bias1 = bias ? _mm512_maskz_loadu_ps(m1, bias + 16) : _mm512_setzero_ps();
#pragma GCC unroll 12
  for (int r = 0; r < MR; ++r) {
    float* cr = C + r * ldc;
    __m512 v0 = _mm512_fmadd_ps(va, c0[r], bias0), v1 = _mm512_fmadd_ps(va, c1[r], bias1);
    if (beta != 0.f) {
      v0 = _mm512_fmadd_ps(vb, _mm512_maskz_loadu_ps(m0, cr), v0);
      v1 = _mm512_fmadd_ps(vb, _mm512_maskz_loadu_ps(m1, cr + 16), v1);
    }
    _mm512_mask_storeu_ps(cr, m0, v0);
    _mm512_mask_storeu_ps(cr + 16, m1, v1);
  }
}

using KernelNn = void (*)(int64_t, const float*, const float*, float, float, float*, int64_t, __mmask16, __mmask16,
                          const float*);
constexpr KernelNn kKernelsNn[kMr + 1] = {nullptr,          kernel_nn<1>,  kernel_nn<2>, kernel_nn<3>, kernel_nn<4>,
                                          kernel_nn<5>,     kernel_nn<6>,  kernel_nn<7>, kernel_nn<8>, kernel_nn<9>,
                                          kernel_nn<10>,    kernel_nn<11>, kernel_nn<12>};


// In-register transpose of a 16×16 block: r[i] lane j <- r[j] lane i.
inline void transpose16(__m512 r[16]) {
  __m512 t[16];
  for (int i = 0; i < 8; ++i) {
    t[2 * i] = _mm512_unpacklo_ps(r[2 * i], r[2 * i + 1]);
    t[2 * i + 1] = _mm512_unpackhi_ps(r[2 * i], r[2 * i + 1]);
  }
  for (int i = 0; i < 4; ++i) {
    const __m512d a0 = _mm512_castps_pd(t[4 * i]), a1 = _mm512_castps_pd(t[4 * i + 1]),
                  a2 = _mm512_castps_pd(t[4 * i + 2]), a3 = _mm512_castps_pd(t[4 * i + 3]);
    r[4 * i] = _mm512_castpd_ps(_mm512_unpacklo_pd(a0, a2));
    r[4 * i + 1] = _mm512_castpd_ps(_mm512_unpackhi_pd(a0, a2));
    r[4 * i + 2] = _mm512_castpd_ps(_mm512_unpacklo_pd(a1, a3));
    r[4 * i + 3] = _mm512_castpd_ps(_mm512_unpackhi_pd(a1, a3));
  }
  for (int i = 0; i < 4; ++i) {
    t[i] = _mm512_shuffle_f32x4(r[i], r[4 + i], 0x88);
    t[4 + i] = _mm512_shuffle_f32x4(r[i], r[4 + i], 0xdd);
    t[8 + i] = _mm512_shuffle_f32x4(r[8 + i], r[12 + i], 0x88);
    t[12 + i] = _mm512_shuffle_f32x4(r[8 + i], r[12 + i], 0xdd);
  }
  for (int i = 0; i < 8; ++i) {
    r[i] = _mm512_shuffle_f32x4(t[i], t[8 + i], 0x88);
    r[8 + i] = _mm512_shuffle_f32x4(t[i], t[8 + i], 0xdd);
  }
}

// dst (kl × 32, zero-padded past w columns) = B(k0 + k, j0 + c) for a B given
// transposed: B(k, j) = Bt[j·ldb + k]. 16×16 blocks go through registers.
void pack_panel_trans(float* dst, const float* Bt, int64_t ldb, int64_t j0, int64_t w, int64_t k0, int64_t kl) {
  int64_t k = 0;
  if (w == kNr) {
    for (; k + 16 <= kl; k += 16) {
      for (int half = 0; half < 2; ++half) {
        __m512 r[16];
        for (int c = 0; c < 16; ++c) r[c] = _mm512_loadu_ps(Bt + (j0 + half * 16 + c) * ldb + k0 + k);
        transpose16(r);
        for (int i = 0; i < 16; ++i) _mm512_store_ps(dst + (k + i) * kNr + half * 16, r[i]);
      }
    }
  }
  for (; k < kl; ++k) {
    float* d = dst + k * kNr;
    for (int64_t c = 0; c < w; ++c) d[c] = Bt[(j0 + c) * ldb + k0 + k];
    for (int64_t c = w; c < kNr; ++c) d[c] = 0.f;
  }
}

// dst (kl × width, k-major, row stride dst_ld) = rows [0, rows) of a row-major A
// block (row stride lda), zero in the lanes [rows, width); width ≤ 16.
void pack_tile_rows(float* dst, int64_t dst_ld, const float* src, int64_t lda, int rows, int width, int64_t kl) {
  int64_t k = 0;
  const __mmask16 m = tail_mask(width);
  for (; k + 16 <= kl; k += 16) {
    __m512 r[16];
    for (int i = 0; i < 16; ++i) r[i] = i < rows ? _mm512_loadu_ps(src + i * lda + k) : _mm512_setzero_ps();
    transpose16(r);
    for (int i = 0; i < 16; ++i) _mm512_mask_storeu_ps(dst + (k + i) * dst_ld, m, r[i]);
  }
  for (; k < kl; ++k)
    for (int i = 0; i < width; ++i) dst[k * dst_ld + i] = i < rows ? src[i * lda + k] : 0.f;
}

void pack_panel(float* dst, const float* B, int64_t ldb, int64_t j0, int64_t w, int64_t k0, int64_t kl) {
  const float* src = B + k0 * ldb + j0;
  for (int64_t k = 0; k < kl; ++k) {
    for (int64_t c = 0; c < w; ++c) dst[k * kNr + c] = src[k * ldb + c];
    for (int64_t c = w; c < kNr; ++c) dst[k * kNr + c] = 0.f;
  }
}

// ---- small M, B transposed: dot products without packing -------------------
//
// A linear's forward at batch 1 is x·Wᵀ with M = 32 (or 64) rows and W of N×K:
// the packed path above transposes all of W into panels for only 2·M·K·N flops,
// which at M = 32 costs about as much as the arithmetic. Here both operands are
// read in place along their contiguous K: a register tile of 4 rows of A × 4
// rows of B holds 16 vector accumulators of 16-lane partial products, reduced
// horizontally once at the end. W's 4 rows (≤ 16 KiB at K = 1024) stay in L1
// while every row of A passes over them, so W is streamed from memory once.

// 16 accumulators -> one vector, lane i = the sum of all lanes of v[i] (a
// transpose-and-add tree: 45 shuffles/adds instead of 16 full reductions).
__attribute__((always_inline)) inline __m512 reduce16(const __m512 v[16]) {
  __m512 w[8], x[4], y[2];
  for (int i = 0; i < 8; ++i)  // 256-bit halves: lanes 0-7 from v[2i], 8-15 from v[2i+1]
    w[i] = _mm512_add_ps(_mm512_shuffle_f32x4(v[2 * i], v[2 * i + 1], 0x44),
                         _mm512_shuffle_f32x4(v[2 * i], v[2 * i + 1], 0xEE));
  for (int i = 0; i < 4; ++i)  // 128-bit quarters: quarter q holds v[4i + q]
    x[i] = _mm512_add_ps(_mm512_shuffle_f32x4(w[2 * i], w[2 * i + 1], 0x88),
                         _mm512_shuffle_f32x4(w[2 * i], w[2 * i + 1], 0xDD));
  for (int i = 0; i < 2; ++i) {  // 64-bit pairs: quarter q holds v[8i + q] (floats 0-1), v[8i + 4 + q] (2-3);
    // the casts only move bits, the adds are float adds
    const __m512d a = _mm512_castps_pd(x[2 * i]), b = _mm512_castps_pd(x[2 * i + 1]);
    y[i] = _mm512_add_ps(_mm512_castpd_ps(_mm512_unpacklo_pd(a, b)), _mm512_castpd_ps(_mm512_unpackhi_pd(a, b)));
  }
  // Adjacent floats: lane 4q + j = v[q + 4j].
  return _mm512_add_ps(_mm512_shuffle_ps(y[0], y[1], _MM_SHUFFLE(2, 0, 2, 0)),
                       _mm512_shuffle_ps(y[0], y[1], _MM_SHUFFLE(3, 1, 3, 1)));
}

__attribute__((always_inline)) inline __m128 quarter(__m512 v, int q) {
  switch (q) {
    case 0: return _mm512_castps512_ps128(v);
    case 1: return _mm512_extractf32x4_ps(v, 1);
    case 2: return _mm512_extractf32x4_ps(v, 2);
    default: return _mm512_extractf32x4_ps(v, 3);
  }
}

// C[0:MR, 0:NR] = alpha·A[0:MR, :]·B[0:NR, :]ᵀ + beta·C [+ bias]; A, B row-major along K.
// Accumulator c·4 + r holds (row r, column c), so reduce16's lane 4r + c is C(r, c).
template <int MR, int NR>
void kernel_dot(int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb, float alpha, float beta,
                float* C, int64_t ldc, const float* bias) {
  __m512 acc[16];
  for (int i = 0; i < 16; ++i) acc[i] = _mm512_setzero_ps();
  int64_t k = 0;
  for (; k + 16 <= K; k += 16) {
    __m512 a[MR];
#pragma GCC unroll 4
    for (int r = 0; r < MR; ++r) a[r] = _mm512_loadu_ps(A + r * lda + k);
#pragma GCC unroll 4
    for (int c = 0; c < NR; ++c) {
      const __m512 b = _mm512_loadu_ps(B + c * ldb + k);
#pragma GCC unroll 4
      for (int r = 0; r < MR; ++r) acc[c * 4 + r] = _mm512_fmadd_ps(a[r], b, acc[c * 4 + r]);
    }
  }
  if (k < K) {
    const __mmask16 m = tail_mask(K - k);
    __m512 a[MR];
#pragma GCC unroll 4
    for (int r = 0; r < MR; ++r) a[r] = _mm512_maskz_loadu_ps(m, A + r * lda + k);
#pragma GCC unroll 4
    for (int c = 0; c < NR; ++c) {
      const __m512 b = _mm512_maskz_loadu_ps(m, B + c * ldb + k);
#pragma GCC unroll 4
      for (int r = 0; r < MR; ++r) acc[c * 4 + r] = _mm512_fmadd_ps(a[r], b, acc[c * 4 + r]);
    }
  }
  const __mmask8 cm = static_cast<__mmask8>((1u << NR) - 1u);
  __m512 out = _mm512_mul_ps(_mm512_set1_ps(alpha), reduce16(acc));
  if (bias) out = _mm512_add_ps(out, _mm512_broadcast_f32x4(_mm_maskz_loadu_ps(cm, bias)));
#pragma GCC unroll 4
  for (int r = 0; r < MR; ++r) {
    __m128 o = quarter(out, r);
    if (beta != 0.f) o = _mm_fmadd_ps(_mm_set1_ps(beta), _mm_maskz_loadu_ps(cm, C + r * ldc), o);
    _mm_mask_storeu_ps(C + r * ldc, cm, o);
  }
}

// ---- small M, B transposed: Cᵀ = B·Aᵀ with B read in place ------------------
//
// The main small-M path (gemm_small_tb). Transposed, x·Wᵀ is Cᵀ = W·xᵀ: W (N×K,
// row-major) is the broadcast operand, read in place row by row, and only xᵀ
// (K × 32, at most 128 KiB) is packed. A register tile is 12 rows of W × 32 rows
// of x (24 accumulators, 2 vector loads + 12 broadcasts per 24 FMAs), written
// back through two 16×16 register transposes. W is streamed from memory once.

constexpr int kJr = 12;  // rows of B (= columns of C) per register tile
constexpr int kIw = 32;  // rows of A (= rows of C) per packed chunk

// C[0:rows, 0:JR] = alpha·A·B[0:JR, :]ᵀ + beta·C [+ bias], A given packed as
// At (K × 16·IV, k-major, zero past `rows`).
template <int JR, int IV>
void kernel_tb(int64_t K, const float* At, const float* B, int64_t ldb, float alpha, float beta, float* C,
               int64_t ldc, int rows, const float* bias) {
  __m512 acc[IV][JR];
#pragma GCC unroll 12
  for (int r = 0; r < JR; ++r)
    for (int v = 0; v < IV; ++v) acc[v][r] = _mm512_setzero_ps();
  for (int64_t k = 0; k < K; ++k) {
    // The next tile's 12 rows of B, one cache line per row every 16 k: a batch-1
    // forward streams 21 MB of weights, which do not stay in cache between calls.
    // Into L1 while the next tile fits beside this one (K ≤ 256: 2 × 12 KiB), else into L2.
    if ((k & 15) == 0) {
      if (K <= 256) {
#pragma GCC unroll 12
        for (int r = 0; r < JR; ++r) _mm_prefetch(reinterpret_cast<const char*>(B + (r + kJr) * ldb + k), _MM_HINT_T0);
      } else {
#pragma GCC unroll 12
        for (int r = 0; r < JR; ++r) _mm_prefetch(reinterpret_cast<const char*>(B + (r + kJr) * ldb + k), _MM_HINT_T1);
      }
    }
    __m512 a[IV];
    for (int v = 0; v < IV; ++v) a[v] = _mm512_load_ps(At + k * kIw + 16 * v);
#pragma GCC unroll 12
    for (int r = 0; r < JR; ++r) {
      const __m512 b = _mm512_set1_ps(B[r * ldb + k]);
      for (int v = 0; v < IV; ++v) acc[v][r] = _mm512_fmadd_ps(a[v], b, acc[v][r]);
    }
  }
  const __mmask16 cm = tail_mask(JR);
  const __m512 va = _mm512_set1_ps(alpha), vb = _mm512_set1_ps(beta);
  const __m512 bv = bias ? _mm512_maskz_loadu_ps(cm, bias) : _mm512_setzero_ps();
  for (int v = 0; v < IV; ++v) {
    __m512 t[16];
    for (int r = 0; r < 16; ++r) t[r] = r < JR ? acc[v][r] : _mm512_setzero_ps();
    transpose16(t);  // t[i] lane r = C(16v + i, r)
    const int n = static_cast<int>(min64(16, rows - 16 * v));
    for (int i = 0; i < n; ++i) {
      float* cr = C + (16 * v + i) * ldc;
      __m512 o = _mm512_fmadd_ps(va, t[i], bv);
      if (beta != 0.f) o = _mm512_fmadd_ps(vb, _mm512_maskz_loadu_ps(cm, cr), o);
      _mm512_mask_storeu_ps(cr, cm, o);
    }
  }
}

using KernelTb = void (*)(int64_t, const float*, const float*, int64_t, float, float, float*, int64_t, int,
                          const float*);
template <int IV>
constexpr KernelTb kKernelsTb[kJr] = {kernel_tb<1, IV>, kernel_tb<2, IV>,  kernel_tb<3, IV>,  kernel_tb<4, IV>,
                                      kernel_tb<5, IV>, kernel_tb<6, IV>,  kernel_tb<7, IV>,  kernel_tb<8, IV>,
                                      kernel_tb<9, IV>, kernel_tb<10, IV>, kernel_tb<11, IV>, kernel_tb<12, IV>};

// At (K × 32, k-major) = rows [0, rows) of A (row stride lda), zero past them:
// two 16-lane halves.
void pack_at(float* At, const float* A, int64_t lda, int rows, int64_t K) {
  for (int h = 0; h < 2; ++h)
    pack_tile_rows(At + 16 * h, kIw, A + 16 * h * lda, lda, static_cast<int>(max64(0, min64(16, rows - 16 * h))), 16, K);
}

using KernelDot = void (*)(int64_t, const float*, int64_t, const float*, int64_t, float, float, float*, int64_t,
                           const float*);
constexpr KernelDot kKernelsDot[4][4] = {
    {kernel_dot<1, 1>, kernel_dot<1, 2>, kernel_dot<1, 3>, kernel_dot<1, 4>},
    {kernel_dot<2, 1>, kernel_dot<2, 2>, kernel_dot<2, 3>, kernel_dot<2, 4>},
    {kernel_dot<3, 1>, kernel_dot<3, 2>, kernel_dot<3, 3>, kernel_dot<3, 4>},
    {kernel_dot<4, 1>, kernel_dot<4, 2>, kernel_dot<4, 3>, kernel_dot<4, 4>}};

// Column block: its packed K chunk (256 × nc) stays in L2 (≤ 512 KiB).
int64_t column_block(int64_t N) { return min64((N + kNr - 1) / kNr * kNr, 512); }
constexpr int64_t kMc = 120;  // rows of A packed at once (10 tiles; ≤ 120 KiB)

// 12 independent accumulators: enough to cover 2-4 FMA pipes × 4-cycle latency.
double fma_loop(int64_t iterations) {
  constexpr int kAcc = 12;
  __m512 acc[kAcc];
  for (int i = 0; i < kAcc; ++i) acc[i] = _mm512_set1_ps(1.f + 1e-3f * static_cast<float>(i));
  const __m512 m = _mm512_set1_ps(0.9999999f), a = _mm512_set1_ps(1e-7f);
  for (int64_t it = 0; it < iterations; ++it) {
#pragma GCC unroll 12
    for (int i = 0; i < kAcc; ++i) acc[i] = _mm512_fmadd_ps(acc[i], m, a);
  }
  __m512 s = acc[0];
  for (int i = 1; i < kAcc; ++i) s = _mm512_add_ps(s, acc[i]);
  volatile float sink = _mm512_reduce_add_ps(s);  // keeps the loop alive
  (void)sink;
  return 2.0 * 16 * kAcc * static_cast<double>(iterations);
}

// The level as gemm_kernels_driver.h sees it.
struct Avx512 {
  static constexpr int kMr = isa::kMr, kNr = isa::kNr;
  static constexpr int64_t kKc = kKcNn, kMc = isa::kMc, kPackSlack = 0;  // masked stores: no overrun
  static constexpr int kIw = isa::kIw, kJr = isa::kJr;
  static constexpr int64_t kSmallMaxM = isa::kSmallMaxM, kSmallMaxMK = isa::kSmallMaxMK, kDotMaxM = isa::kDotMaxM;
  static constexpr int kDotRows = 4, kDotCols = 4;
  static int64_t column_block(int64_t N) { return isa::column_block(N); }
  static void kernel_nn(int mr, int64_t kl, const float* Ap, const float* Bp, float alpha, float beta, float* C,
                        int64_t ldc, int w, const float* bias) {
    kKernelsNn[mr](kl, Ap, Bp, alpha, beta, C, ldc, tail_mask(w), tail_mask(max64(0, w - 16)), bias);
  }
  static void kernel_tb(int jr, int rows, int64_t K, const float* At, const float* B, int64_t ldb, float alpha,
                        float beta, float* C, int64_t ldc, const float* bias) {
    const KernelTb kern = rows > 16 ? kKernelsTb<2>[jr - 1] : kKernelsTb<1>[jr - 1];
    kern(K, At, B, ldb, alpha, beta, C, ldc, rows, bias);
  }
  static void kernel_dot(int mr, int nr, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
                         float alpha, float beta, float* C, int64_t ldc, const float* bias) {
    kKernelsDot[mr - 1][nr - 1](K, A, lda, B, ldb, alpha, beta, C, ldc, bias);
  }
  static constexpr auto pack_panel = isa::pack_panel;
  static constexpr auto pack_panel_trans = isa::pack_panel_trans;
  static constexpr auto pack_rows_t = isa::pack_tile_rows;
  static constexpr auto pack_at = isa::pack_at;
  static constexpr auto fma_loop = isa::fma_loop;
};

}  // namespace

const Table kAvx512 = make_table<Avx512>("avx512");

}  // namespace caslayout::gemm_kernels::isa
