// AVX2 + FMA SGEMM kernels (8-lane vectors, 16 ymm registers), one level of
// core/ops/gemm_kernels.h. Compiled with -mavx2 -mfma -mno-avx512f
// (core/CMakeLists.txt) and called only on a CPU that has AVX2 and FMA.
// gemm_kernels_isa.h says why this file uses no std templates or header-inline
// library code and keeps everything in an anonymous namespace.
//
// The same structure as the AVX-512 level, sized for 16 registers: B is packed
// per 256-deep K chunk into 16-column panels (a copy, or 8×8 register
// transposes when B is given transposed, as a linear's weight is), A into 6-row
// tiles, and a 6×16 register tile (12 accumulators + 2 B vectors + 1 broadcast)
// runs 12 FMAs per 2 vector loads and 6 broadcasts. x·Wᵀ with few rows skips
// the packing of W (gemm_small_tb), as on AVX-512. The blocking loops around
// these kernels are gemm_kernels_driver.h's, shared with the AVX-512 level;
// this file holds what differs: register kernels, packing, tile sizes.
#include <immintrin.h>

#include <cstdint>

#include "core/ops/gemm_kernels_isa.h"

namespace caslayout::gemm_kernels::isa {

namespace {

#include "core/ops/gemm_kernels_driver.h"

// Lanes [0, n) set, n clamped to [0, 8], for _mm256_maskload_ps / _mm256_maskstore_ps
// (masked-off lanes are neither read nor written, and never fault).
__m256i lane_mask(int64_t n) {
  static const int32_t kOnesThenZeros[16] = {-1, -1, -1, -1, -1, -1, -1, -1, 0, 0, 0, 0, 0, 0, 0, 0};
  const int64_t c = n < 0 ? 0 : (n > 8 ? 8 : n);
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kOnesThenZeros + 8 - c));
}

// In-register transpose of an 8×8 block: r[i] lane j <- r[j] lane i.
__attribute__((always_inline)) inline void transpose8(__m256 r[8]) {
  __m256 t[8], s[8];
  for (int i = 0; i < 4; ++i) {  // t[2i] = r2i_0 r2i+1_0 r2i_1 r2i+1_1 | (same for lanes 4, 5)
    t[2 * i] = _mm256_unpacklo_ps(r[2 * i], r[2 * i + 1]);
    t[2 * i + 1] = _mm256_unpackhi_ps(r[2 * i], r[2 * i + 1]);
  }
  for (int i = 0; i < 2; ++i) {  // s[4i + c] = column c (low half) / c + 4 (high half) of rows 4i..4i+3
    s[4 * i] = _mm256_shuffle_ps(t[4 * i], t[4 * i + 2], 0x44);
    s[4 * i + 1] = _mm256_shuffle_ps(t[4 * i], t[4 * i + 2], 0xEE);
    s[4 * i + 2] = _mm256_shuffle_ps(t[4 * i + 1], t[4 * i + 3], 0x44);
    s[4 * i + 3] = _mm256_shuffle_ps(t[4 * i + 1], t[4 * i + 3], 0xEE);
  }
  for (int i = 0; i < 4; ++i) {
    r[i] = _mm256_permute2f128_ps(s[i], s[4 + i], 0x20);
    r[4 + i] = _mm256_permute2f128_ps(s[i], s[4 + i], 0x31);
  }
}

// ---- packed path ----------------------------------------------------------------

constexpr int kMr = 6;   // rows of a register tile
constexpr int kNr = 16;  // columns of a register tile (two vectors)
constexpr int64_t kKc = 256;
// Column block: its packed K chunk (kKc × kNc = 256 KiB) stays in a 512 KiB L2
// beside the packed A block.
constexpr int64_t kNc = 256;
constexpr int64_t kMc = 96;  // rows of A packed at once (16 tiles; 96 KiB)
// 8-float stores of pack_rows_t run up to 8 floats past a tile narrower than 8 (the next
// tile overwrites them); the A block keeps this much slack behind it.
constexpr int64_t kPackSlack = 16;

// C[0:MR, 0:w] = alpha·Ap·Bp + beta·C [+ bias] over kl; Ap: kl×MR interleaved,
// Bp: kl×16, bias: w columns or null. w < 16 (the right edge) goes through masks.
template <int MR>
void kernel_nn(int64_t kl, const float* Ap, const float* Bp, float alpha, float beta, float* C, int64_t ldc, int w,
               const float* bias) {
  __m256 c0[MR], c1[MR];
#pragma GCC unroll 6
  for (int r = 0; r < MR; ++r) c0[r] = c1[r] = _mm256_setzero_ps();
  for (int64_t k = 0; k < kl; ++k) {
    const __m256 b0 = _mm256_load_ps(Bp + k * kNr), b1 = _mm256_load_ps(Bp + k * kNr + 8);
    const float* ak = Ap + k * MR;
#pragma GCC unroll 6
    for (int r = 0; r < MR; ++r) {
      const __m256 a = _mm256_broadcast_ss(ak + r);
      c0[r] = _mm256_fmadd_ps(a, b0, c0[r]);
      c1[r] = _mm256_fmadd_ps(a, b1, c1[r]);
    }
  }
  const __m256 va = _mm256_set1_ps(alpha), vb = _mm256_set1_ps(beta);
  if (w == kNr) {
    const __m256 bias0 = bias ? _mm256_loadu_ps(bias) : _mm256_setzero_ps();
    const __m256 bias1 = bias ? _mm256_loadu_ps(bias + 8) : _mm256_setzero_ps();
#pragma GCC unroll 6
    for (int r = 0; r < MR; ++r) {
      float* cr = C + r * ldc;
      __m256 v0 = _mm256_fmadd_ps(va, c0[r], bias0), v1 = _mm256_fmadd_ps(va, c1[r], bias1);
      if (beta != 0.f) {
        v0 = _mm256_fmadd_ps(vb, _mm256_loadu_ps(cr), v0);
        v1 = _mm256_fmadd_ps(vb, _mm256_loadu_ps(cr + 8), v1);
      }
      _mm256_storeu_ps(cr, v0);
      _mm256_storeu_ps(cr + 8, v1);
    }
    return;
  }
  const __m256i m0 = lane_mask(w), m1 = lane_mask(w - 8);
  const __m256 bias0 = bias ? _mm256_maskload_ps(bias, m0) : _mm256_setzero_ps();
  const __m256 bias1 = bias ? _mm256_maskload_ps(bias + 8, m1) : _mm256_setzero_ps();
  // Every loop over the accumulators is unrolled in full: one loop with a
  // run-time index makes GCC keep c0/c1 in memory, storing them on every k.
#pragma GCC unroll 6
  for (int r = 0; r < MR; ++r) {
    float* cr = C + r * ldc;
    __m256 v0 = _mm256_fmadd_ps(va, c0[r], bias0), v1 = _mm256_fmadd_ps(va, c1[r], bias1);
    if (beta != 0.f) {
      v0 = _mm256_fmadd_ps(vb, _mm256_maskload_ps(cr, m0), v0);
      v1 = _mm256_fmadd_ps(vb, _mm256_maskload_ps(cr + 8, m1), v1);
    }
    _mm256_maskstore_ps(cr, m0, v0);
    _mm256_maskstore_ps(cr + 8, m1, v1);
  }
}

using KernelNn = void (*)(int64_t, const float*, const float*, float, float, float*, int64_t, int, const float*);
constexpr KernelNn kKernelsNn[kMr + 1] = {nullptr,      kernel_nn<1>, kernel_nn<2>, kernel_nn<3>,
                                          kernel_nn<4>, kernel_nn<5>, kernel_nn<6>};

// dst (kl × 16, zero-padded past w columns) = B(k0 + k, j0 + c) for a B given
// transposed: B(k, j) = Bt[j·ldb + k]. 8×8 blocks go through registers.
void pack_panel_trans(float* dst, const float* Bt, int64_t ldb, int64_t j0, int64_t w, int64_t k0, int64_t kl) {
  int64_t k = 0;
  if (w == kNr) {
    for (; k + 8 <= kl; k += 8) {
      for (int half = 0; half < 2; ++half) {
        __m256 r[8];
        for (int c = 0; c < 8; ++c) r[c] = _mm256_loadu_ps(Bt + (j0 + half * 8 + c) * ldb + k0 + k);
        transpose8(r);
        for (int i = 0; i < 8; ++i) _mm256_store_ps(dst + (k + i) * kNr + half * 8, r[i]);
      }
    }
  }
  for (; k < kl; ++k) {
    float* d = dst + k * kNr;
    for (int64_t c = 0; c < w; ++c) d[c] = Bt[(j0 + c) * ldb + k0 + k];
    for (int64_t c = w; c < kNr; ++c) d[c] = 0.f;
  }
}

void pack_panel(float* dst, const float* B, int64_t ldb, int64_t j0, int64_t w, int64_t k0, int64_t kl) {
  const float* src = B + k0 * ldb + j0;
  if (w == kNr) {
    for (int64_t k = 0; k < kl; ++k) {
      _mm256_store_ps(dst + k * kNr, _mm256_loadu_ps(src + k * ldb));
      _mm256_store_ps(dst + k * kNr + 8, _mm256_loadu_ps(src + k * ldb + 8));
    }
    return;
  }
  for (int64_t k = 0; k < kl; ++k) {
    for (int64_t c = 0; c < w; ++c) dst[k * kNr + c] = src[k * ldb + c];
    for (int64_t c = w; c < kNr; ++c) dst[k * kNr + c] = 0.f;
  }
}

// dst (kl × width, k-major, row stride dst_ld) = rows [0, rows) of a row-major
// block (row stride lda), zero in the lanes [rows, width); rows ≤ width ≤ 8.
// Full 8-k blocks store 8 floats per k in ascending order: with dst_ld < 8 each
// store's surplus lanes are overwritten by the next one, and the last one runs
// up to 8 floats past the tile (kPackSlack).
void pack_rows_t(float* dst, int64_t dst_ld, const float* src, int64_t lda, int rows, int width, int64_t kl) {
  int64_t k = 0;
  for (; k + 8 <= kl; k += 8) {
    __m256 r[8];
    for (int i = 0; i < 8; ++i) r[i] = i < rows ? _mm256_loadu_ps(src + i * lda + k) : _mm256_setzero_ps();
    transpose8(r);
    for (int i = 0; i < 8; ++i) _mm256_storeu_ps(dst + (k + i) * dst_ld, r[i]);
  }
  for (; k < kl; ++k)
    for (int i = 0; i < width; ++i) dst[k * dst_ld + i] = i < rows ? src[i * lda + k] : 0.f;
}

// ---- small M, B transposed: dot products without packing -------------------
//
// For the few rows (M ≤ kDotMaxM, or the rows left after full chunks) where the
// broadcast tile below would be load-bound: a tile of 3 rows of A × 4 rows of B,
// both read in place along their contiguous K, 12 vector accumulators reduced
// horizontally once at the end.

// [sum v0, sum v1, sum v2, sum v3]
__attribute__((always_inline)) inline __m128 hsum4(__m256 v0, __m256 v1, __m256 v2, __m256 v3) {
  const __m256 h = _mm256_hadd_ps(_mm256_hadd_ps(v0, v1), _mm256_hadd_ps(v2, v3));
  return _mm_add_ps(_mm256_castps256_ps128(h), _mm256_extractf128_ps(h, 1));
}

// C[0:MR, 0:NR] = alpha·A[0:MR, :]·B[0:NR, :]ᵀ + beta·C [+ bias]; A, B row-major along K.
template <int MR, int NR>
void kernel_dot(int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb, float alpha, float beta,
                float* C, int64_t ldc, const float* bias) {
  __m256 acc[MR][4];
#pragma GCC unroll 3
  for (int r = 0; r < MR; ++r)
#pragma GCC unroll 4
    for (int c = 0; c < 4; ++c) acc[r][c] = _mm256_setzero_ps();
  int64_t k = 0;
  for (; k + 8 <= K; k += 8) {
    __m256 a[MR];
#pragma GCC unroll 3
    for (int r = 0; r < MR; ++r) a[r] = _mm256_loadu_ps(A + r * lda + k);
#pragma GCC unroll 4
    for (int c = 0; c < NR; ++c) {
      const __m256 b = _mm256_loadu_ps(B + c * ldb + k);
#pragma GCC unroll 3
      for (int r = 0; r < MR; ++r) acc[r][c] = _mm256_fmadd_ps(a[r], b, acc[r][c]);
    }
  }
  if (k < K) {
    const __m256i m = lane_mask(K - k);
    __m256 a[MR];
#pragma GCC unroll 3
    for (int r = 0; r < MR; ++r) a[r] = _mm256_maskload_ps(A + r * lda + k, m);
#pragma GCC unroll 4
    for (int c = 0; c < NR; ++c) {
      const __m256 b = _mm256_maskload_ps(B + c * ldb + k, m);
#pragma GCC unroll 3
      for (int r = 0; r < MR; ++r) acc[r][c] = _mm256_fmadd_ps(a[r], b, acc[r][c]);
    }
  }
  alignas(16) float out[4];
#pragma GCC unroll 3
  for (int r = 0; r < MR; ++r) {
    _mm_store_ps(out, _mm_mul_ps(_mm_set1_ps(alpha), hsum4(acc[r][0], acc[r][1], acc[r][2], acc[r][3])));
    float* cr = C + r * ldc;
    for (int c = 0; c < NR; ++c) {
      float v = out[c] + (bias ? bias[c] : 0.f);
      if (beta != 0.f) v += beta * cr[c];
      cr[c] = v;
    }
  }
}

using KernelDot = void (*)(int64_t, const float*, int64_t, const float*, int64_t, float, float, float*, int64_t,
                           const float*);
constexpr int kDotRows = 3, kDotCols = 4;
constexpr KernelDot kKernelsDot[kDotRows][kDotCols] = {
    {kernel_dot<1, 1>, kernel_dot<1, 2>, kernel_dot<1, 3>, kernel_dot<1, 4>},
    {kernel_dot<2, 1>, kernel_dot<2, 2>, kernel_dot<2, 3>, kernel_dot<2, 4>},
    {kernel_dot<3, 1>, kernel_dot<3, 2>, kernel_dot<3, 3>, kernel_dot<3, 4>}};

// ---- small M, B transposed: Cᵀ = B·Aᵀ with B read in place ------------------
//
// x·Wᵀ with few rows is computed as Cᵀ = W·xᵀ: W (N×K, row-major) is the
// broadcast operand, read in place row by row, and only xᵀ (K × 16 per chunk)
// is packed. A register tile is 6 rows of W × 16 rows of x (12 accumulators,
// 2 vector loads + 6 broadcasts per 12 FMAs), written back through 8×8
// register transposes. W is streamed from memory once.

constexpr int kJr = 6;   // rows of B (= columns of C) per register tile
constexpr int kIw = 16;  // rows of A (= rows of C) per packed chunk
// x·Wᵀ with at most this many rows takes gemm_small_tb (no packing of W) ...
constexpr int64_t kSmallMaxM = 128;
// ... as long as the packed xᵀ (M·K floats, ≤ 256 KiB) stays in L2 beside the stream of W.
constexpr int64_t kSmallMaxMK = 65536;
// Rows of A that go through the dot-product kernel instead (see kernel_dot).
constexpr int64_t kDotMaxM = 4;

// C[0:rows, 0:JR] = alpha·A·B[0:JR, :]ᵀ + beta·C [+ bias], A given packed as
// At (K × 8·IV, k-major, zero past `rows`).
template <int JR, int IV>
void kernel_tb(int64_t K, const float* At, const float* B, int64_t ldb, float alpha, float beta, float* C,
               int64_t ldc, int rows, const float* bias) {
  __m256 acc[IV][JR];
#pragma GCC unroll 6
  for (int r = 0; r < JR; ++r)
#pragma GCC unroll 2
    for (int v = 0; v < IV; ++v) acc[v][r] = _mm256_setzero_ps();
  for (int64_t k = 0; k < K; ++k) {
    // The next tile's rows of B, one cache line per row every 16 k: a batch-1
    // forward streams more weights than stay in cache between calls.
    if ((k & 15) == 0) {
#pragma GCC unroll 6
      for (int r = 0; r < JR; ++r) _mm_prefetch(reinterpret_cast<const char*>(B + (r + kJr) * ldb + k), _MM_HINT_T0);
    }
    __m256 a[IV];
#pragma GCC unroll 2
    for (int v = 0; v < IV; ++v) a[v] = _mm256_load_ps(At + k * kIw + 8 * v);
#pragma GCC unroll 6
    for (int r = 0; r < JR; ++r) {
      const __m256 b = _mm256_broadcast_ss(B + r * ldb + k);
#pragma GCC unroll 2
      for (int v = 0; v < IV; ++v) acc[v][r] = _mm256_fmadd_ps(a[v], b, acc[v][r]);
    }
  }
  const __m256i cm = lane_mask(JR);
  const __m256 va = _mm256_set1_ps(alpha), vb = _mm256_set1_ps(beta);
  const __m256 bv = bias ? _mm256_maskload_ps(bias, cm) : _mm256_setzero_ps();
#pragma GCC unroll 2
  for (int v = 0; v < IV; ++v) {
    __m256 t[8];
#pragma GCC unroll 8
    for (int r = 0; r < 8; ++r) t[r] = r < JR ? acc[v][r] : _mm256_setzero_ps();
    transpose8(t);  // t[i] lane r = C(8v + i, r)
    const int n = static_cast<int>(min64(8, rows - 8 * v));
    for (int i = 0; i < n; ++i) {
      float* cr = C + (8 * v + i) * ldc;
      __m256 o = _mm256_fmadd_ps(va, t[i], bv);
      if (beta != 0.f) o = _mm256_fmadd_ps(vb, _mm256_maskload_ps(cr, cm), o);
      _mm256_maskstore_ps(cr, cm, o);
    }
  }
}

using KernelTb = void (*)(int64_t, const float*, const float*, int64_t, float, float, float*, int64_t, int,
                          const float*);
template <int IV>
constexpr KernelTb kKernelsTb[kJr] = {kernel_tb<1, IV>, kernel_tb<2, IV>, kernel_tb<3, IV>,
                                      kernel_tb<4, IV>, kernel_tb<5, IV>, kernel_tb<6, IV>};

// At (K × 16, k-major) = rows [0, rows) of A (row stride lda), zero past them: two 8-lane halves.
void pack_at(float* At, const float* A, int64_t lda, int rows, int64_t K) {
  for (int h = 0; h < 2; ++h)
    pack_rows_t(At + 8 * h, kIw, A + 8 * h * lda, lda, static_cast<int>(max64(0, min64(8, rows - 8 * h))), 8, K);
}

// 10 independent accumulators: enough to cover 2 FMA pipes × 4-5 cycles of latency.
double fma_loop(int64_t iterations) {
  constexpr int kAcc = 10;
  __m256 acc[kAcc];
  for (int i = 0; i < kAcc; ++i) acc[i] = _mm256_set1_ps(1.f + 1e-3f * static_cast<float>(i));
  const __m256 m = _mm256_set1_ps(0.9999999f), a = _mm256_set1_ps(1e-7f);
  for (int64_t it = 0; it < iterations; ++it) {
#pragma GCC unroll 10
    for (int i = 0; i < kAcc; ++i) acc[i] = _mm256_fmadd_ps(acc[i], m, a);
  }
  __m256 s = acc[0];
  for (int i = 1; i < kAcc; ++i) s = _mm256_add_ps(s, acc[i]);
  alignas(32) float lanes[8];
  _mm256_store_ps(lanes, s);
  volatile float sink = lanes[0] + lanes[7];  // keeps the loop alive
  (void)sink;
  return 2.0 * 8 * kAcc * static_cast<double>(iterations);
}

// The level as gemm_kernels_driver.h sees it.
struct Avx2 {
  static constexpr int kMr = isa::kMr, kNr = isa::kNr;
  static constexpr int64_t kKc = isa::kKc, kMc = isa::kMc, kPackSlack = isa::kPackSlack;
  static constexpr int kIw = isa::kIw, kJr = isa::kJr;
  static constexpr int64_t kSmallMaxM = isa::kSmallMaxM, kSmallMaxMK = isa::kSmallMaxMK, kDotMaxM = isa::kDotMaxM;
  static constexpr int kDotRows = isa::kDotRows, kDotCols = isa::kDotCols;
  static int64_t column_block(int64_t) { return kNc; }
  static void kernel_nn(int mr, int64_t kl, const float* Ap, const float* Bp, float alpha, float beta, float* C,
                        int64_t ldc, int w, const float* bias) {
    kKernelsNn[mr](kl, Ap, Bp, alpha, beta, C, ldc, w, bias);
  }
  static void kernel_tb(int jr, int rows, int64_t K, const float* At, const float* B, int64_t ldb, float alpha,
                        float beta, float* C, int64_t ldc, const float* bias) {
    const KernelTb kern = rows > 8 ? kKernelsTb<2>[jr - 1] : kKernelsTb<1>[jr - 1];
    kern(K, At, B, ldb, alpha, beta, C, ldc, rows, bias);
  }
  static void kernel_dot(int mr, int nr, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
                         float alpha, float beta, float* C, int64_t ldc, const float* bias) {
    kKernelsDot[mr - 1][nr - 1](K, A, lda, B, ldb, alpha, beta, C, ldc, bias);
  }
  static constexpr auto pack_panel = isa::pack_panel;
  static constexpr auto pack_panel_trans = isa::pack_panel_trans;
  static constexpr auto pack_rows_t = isa::pack_rows_t;
  static constexpr auto pack_at = isa::pack_at;
  static constexpr auto fma_loop = isa::fma_loop;
};

}  // namespace

const Table kAvx2 = make_table<Avx2>("avx2");

}  // namespace caslayout::gemm_kernels::isa
