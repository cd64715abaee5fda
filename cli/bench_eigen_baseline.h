#pragma once
// Plain-Eigen reference kernels for `caslayout bench ops`, compiled in their own
// translation unit WITH Eigen's own OpenMP parallelism (the rest of caslayout
// builds Eigen with EIGEN_DONT_PARALLELIZE and splits work itself). The interface
// is raw pointers so no Eigen type crosses the boundary.
#include <cstdint>

namespace caslayout::cli::eigen_baseline {

void set_threads(int n);
// Y (M×N) = X (M×K) · W^T, W (N×K); row-major.
void gemm_xwt(const float* X, const float* W, float* Y, int64_t M, int64_t N, int64_t K);
// dX (M×K) = dY (M×N) · W (N×K)
void gemm_dx(const float* dY, const float* W, float* dX, int64_t M, int64_t N, int64_t K);
// dW (N×K) = dY^T (N×M) · X (M×K)
void gemm_dw(const float* dY, const float* X, float* dW, int64_t M, int64_t N, int64_t K);
// batch × [m×k]·[k×n], OpenMP loop over the batch, Eigen inside.
void batched(const float* A, const float* B, float* C, int64_t batch, int64_t m, int64_t k, int64_t n);
// Layer norm over rows of X (R×C) with affine gamma/beta, written as Eigen expressions.
void layer_norm(const float* X, const float* gamma, const float* beta, float* Y, int64_t R, int64_t C);
// AdamW over n parameters as Eigen array expressions.
void adamw(float* p, const float* g, float* m, float* v, int64_t n, float lr, float b1, float b2,
           float eps, float wd, int step);
// Attention forward + backward per (b, h) with Eigen, OpenMP over b·h.
// q (B,N,H·D), k/v (B,M,H·D); writes out and dq/dk/dv given dout.
void attention_fwd_bwd(const float* q, const float* k, const float* v, const float* dout, float* out,
                       float* dq, float* dk, float* dv, int64_t B, int64_t N, int64_t M, int64_t H,
                       int64_t D);

}  // namespace caslayout::cli::eigen_baseline
