#pragma once
// Single-threaded AVX-512 SGEMM behind core/ops/matmul.h's gemm().
//
// Why our own: Eigen 3.4's kernel reaches ~64% of one core's peak here
// (PERF.md §2; ~125 GFLOP/s on the model's shapes), this one 140-190 GFLOP/s
// (docs/core-ops.md has the table). Goto-style: B is packed per 256-deep K
// chunk into 32-column panels (a plain copy, or a 16×16 register transpose when
// B is given transposed, as a linear's weight is), A into 12-row tiles, and a
// 12×32 register tile broadcasts A's elements against two B vectors.
// x·Wᵀ with few rows (M ≤ 128, a batch-1 linear has M = 32) skips all that:
// gemm_small_tb below reads W in place and packs only xᵀ.
// β == 0 never reads C (it may hold garbage). Results equal Eigen's up to float
// rounding (another summation order).
#include <cstdint>

namespace caslayout::gemm_kernels {

// True when this build has the AVX-512 kernels (-march=native on an AVX-512 CPU);
// otherwise gemm() below must not be called (matmul.cpp keeps Eigen).
bool available();

// C (M×N, ldc) = α·op(A)·op(B) + β·C [+ bias on every row], row-major, op(X) = Xᵀ
// when the flag is set: A is (M×K) or, transposed, (K×M) with leading dim lda;
// B is (K×N) or (N×K); bias: N floats or null (fused: no extra pass over C).
void gemm(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda,
          const float* B, int64_t ldb, float beta, float* C, int64_t ldc, const float* bias = nullptr);

// The small-M path gemm() takes for x·Wᵀ (no transpose of A, B transposed) when
// M is small: dot products along the contiguous K of both operands, nothing
// packed. Same contract as gemm(); exposed so tests can check it at every M.
void gemm_small_tb(int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda, const float* B,
                   int64_t ldb, float beta, float* C, int64_t ldc, const float* bias = nullptr);
void gemm_dot_tb(int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda, const float* B,
                 int64_t ldb, float beta, float* C, int64_t ldc, const float* bias = nullptr);

}  // namespace caslayout::gemm_kernels
