#include "core/ops/gemm_kernels.h"

#include <algorithm>
#include <cstring>
#include <vector>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace caslayout::gemm_kernels {

#if defined(__AVX512F__)

namespace {

// 64-byte aligned per-thread scratch that only grows (OpenMP keeps its threads,
// so steady-state calls never allocate).
float* scratch(std::vector<float>& buf, size_t n) {
  if (buf.size() < n + 16) buf.resize(n + 16);
  auto p = reinterpret_cast<uintptr_t>(buf.data());
  return reinterpret_cast<float*>((p + 63) & ~uintptr_t{63});
}

__mmask16 tail_mask(int64_t n) { return n >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << n) - 1u); }

// ---- gemm_nn --------------------------------------------------------------------

constexpr int kMr = 12;   // rows of a register tile
constexpr int kNr = 32;   // columns of a register tile (two vectors)
constexpr int64_t kKcNn = 256;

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

// dst (kl × mr, k-major) = rows [0, mr) of a row-major A block (row stride lda).
void pack_tile_rows(float* dst, const float* src, int64_t lda, int mr, int64_t kl) {
  int64_t k = 0;
  const __mmask16 m = tail_mask(mr);
  for (; k + 16 <= kl; k += 16) {
    __m512 r[16];
    for (int i = 0; i < 16; ++i) r[i] = i < mr ? _mm512_loadu_ps(src + i * lda + k) : _mm512_setzero_ps();
    transpose16(r);
    for (int i = 0; i < 16; ++i) _mm512_mask_storeu_ps(dst + (k + i) * mr, m, r[i]);
  }
  for (; k < kl; ++k)
    for (int i = 0; i < mr; ++i) dst[k * mr + i] = src[i * lda + k];
}

void pack_panel(float* dst, const float* B, int64_t ldb, int64_t j0, int64_t w, int64_t k0, int64_t kl) {
  const float* src = B + k0 * ldb + j0;
  for (int64_t k = 0; k < kl; ++k) {
    std::memcpy(dst + k * kNr, src + k * ldb, static_cast<size_t>(w) * sizeof(float));
    if (w < kNr) std::memset(dst + k * kNr + w, 0, static_cast<size_t>(kNr - w) * sizeof(float));
  }
}

}  // namespace

bool available() { return true; }

void gemm(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda,
          const float* B, int64_t ldb, float beta, float* C, int64_t ldc, const float* bias) {
  if (M <= 0 || N <= 0) return;
  if (K <= 0 || alpha == 0.f) {
    for (int64_t i = 0; i < M; ++i)
      for (int64_t j = 0; j < N; ++j)
        C[i * ldc + j] = (beta != 0.f ? beta * C[i * ldc + j] : 0.f) + (bias ? bias[j] : 0.f);
    return;
  }
  // op(A)(i, k) = A[i·a_rs + k·a_ks]
  const int64_t a_rs = trans_a ? 1 : lda, a_ks = trans_a ? lda : 1;
  thread_local std::vector<float> bbuf, abuf;
  // Column block: its packed K chunk (256 × nc) stays in L2 (≤ 512 KiB).
  const int64_t nc = std::min<int64_t>((N + kNr - 1) / kNr * kNr, 512);
  const int64_t mc = 120;  // rows of A packed at once (10 tiles; ≤ 120 KiB)
  float* bp = scratch(bbuf, static_cast<size_t>(kKcNn * nc));
  float* ap = scratch(abuf, static_cast<size_t>(kKcNn * mc));
  for (int64_t j0 = 0; j0 < N; j0 += nc) {
    const int64_t nw = std::min(nc, N - j0);
    const int64_t panels = (nw + kNr - 1) / kNr;
    for (int64_t k0 = 0; k0 < K; k0 += kKcNn) {
      const int64_t kl = std::min(kKcNn, K - k0);
      const float bk = k0 == 0 ? beta : 1.f;
      for (int64_t p = 0; p < panels; ++p) {
        const int64_t w = std::min<int64_t>(kNr, nw - p * kNr);
        if (trans_b) pack_panel_trans(bp + p * kl * kNr, B, ldb, j0 + p * kNr, w, k0, kl);
        else pack_panel(bp + p * kl * kNr, B, ldb, j0 + p * kNr, w, k0, kl);
      }
      for (int64_t i0 = 0; i0 < M; i0 += mc) {
        const int64_t mw = std::min(mc, M - i0);
        // Pack op(A)[i0:i0+mw, k0:k0+kl] tile by tile, k-major within a tile.
        for (int64_t t = 0; t < mw; t += kMr) {
          const int mr = static_cast<int>(std::min<int64_t>(kMr, mw - t));
          float* dst = ap + t * kl;
          const float* src = A + (i0 + t) * a_rs + k0 * a_ks;
          if (a_rs == 1) {
            for (int64_t k = 0; k < kl; ++k)
              std::memcpy(dst + k * mr, src + k * a_ks, static_cast<size_t>(mr) * sizeof(float));
          } else {
            pack_tile_rows(dst, src, a_rs, mr, kl);
          }
        }
        for (int64_t p = 0; p < panels; ++p) {
          const int64_t w = std::min<int64_t>(kNr, nw - p * kNr);
          const __mmask16 m0 = tail_mask(w), m1 = tail_mask(std::max<int64_t>(0, w - 16));
          const float* bpp = bp + p * kl * kNr;
          for (int64_t t = 0; t < mw; t += kMr) {
            const int mr = static_cast<int>(std::min<int64_t>(kMr, mw - t));
            kKernelsNn[mr](kl, ap + t * kl, bpp, alpha, bk, C + (i0 + t) * ldc + j0 + p * kNr, ldc, m0, m1,
                           bias && k0 == 0 ? bias + j0 + p * kNr : nullptr);
          }
        }
      }
    }
  }
}

#else  // no AVX-512: matmul.cpp keeps Eigen

bool available() { return false; }
void gemm(bool, bool, int64_t, int64_t, int64_t, float, const float*, int64_t, const float*, int64_t, float, float*,
          int64_t, const float*) {}

#endif

}  // namespace caslayout::gemm_kernels
