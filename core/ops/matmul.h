#pragma once
// Matrix products. The serial kernel is core/ops/gemm_kernels (AVX-512 or AVX2,
// picked at run time for the CPU; faster than Eigen 3.4 on the model's shapes),
// Eigen's GEMM on a CPU with neither; Eigen's own threading is off
// (EIGEN_DONT_PARALLELIZE). Large products are split over threads by output rows
// or columns, or over K (docs/design/performance.md §2, core/ops/gemm_parallel.cpp).
#include "core/var.h"

namespace caslayout {

// a: (M, K) [or (K, M) if trans_a], b: (K, N) [or (N, K) if trans_b] -> (M, N)
Var matmul(const Var& a, const Var& b, bool trans_a = false, bool trans_b = false);
// Batched: a: (..., M, K), b: (..., K, N) with identical leading dims -> (..., M, N).
Var bmm(const Var& a, const Var& b, bool trans_a = false, bool trans_b = false);
// x: (..., in), w: (out, in), bias: (out) or undefined -> (..., out)
Var linear(const Var& x, const Var& w, const Var& bias = Var());

// How gemm() runs an M×N×K product on `threads` threads (core/ops/gemm_parallel.cpp):
// serially (small products, or inside a parallel region), split by output rows or
// columns, split over K with per-thread partials summed at the end (K much
// larger than the output: the weight gradient dYᵀ·X), or, on one thread inside a
// SerialRegion, split in two column halves with core/pair_thread.h's helper.
enum class GemmSplit { serial, output, k, pair };
GemmSplit gemm_split(int64_t M, int64_t N, int64_t K, int threads);

// Raw GEMM used by the ops above and by fused kernels:
// C (M×N) = alpha·op(A)·op(B) + beta·C, all row-major with leading dims lda/ldb/ldc.
// Splits over threads as gemm_split() says.
void gemm(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A,
          int64_t lda, const float* B, int64_t ldb, float beta, float* C, int64_t ldc,
          bool allow_threads = true);
// The same plus bias (N floats) added to every row of C, fused into the kernel.
void gemm_bias(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A,
               int64_t lda, const float* B, int64_t ldb, float beta, float* C, int64_t ldc, const float* bias,
               bool allow_threads = true);

}  // namespace caslayout
