// Eigen with its own OpenMP threading, for the bench baseline only. The macro
// renames Eigen's namespace in this translation unit so its template instances
// (built with parallel GEMM) cannot collide with the EIGEN_DONT_PARALLELIZE
// instances used by the rest of the binary (one-definition rule).
#undef EIGEN_DONT_PARALLELIZE
#define Eigen EigenOmpBaseline
#include <Eigen/Core>
#include <cmath>
#include <omp.h>

#include "cli/bench_eigen_baseline.h"

namespace caslayout::cli::eigen_baseline {

using Mat = EigenOmpBaseline::Matrix<float, EigenOmpBaseline::Dynamic, EigenOmpBaseline::Dynamic,
                                     EigenOmpBaseline::RowMajor>;
using Map = EigenOmpBaseline::Map<Mat>;
using CMap = EigenOmpBaseline::Map<const Mat>;
using Arr = EigenOmpBaseline::Map<EigenOmpBaseline::ArrayXf>;
using CArr = EigenOmpBaseline::Map<const EigenOmpBaseline::ArrayXf>;

void set_threads(int n) { EigenOmpBaseline::setNbThreads(n); }

void gemm_xwt(const float* X, const float* W, float* Y, int64_t M, int64_t N, int64_t K) {
  Map(Y, M, N).noalias() = CMap(X, M, K) * CMap(W, N, K).transpose();
}
void gemm_dx(const float* dY, const float* W, float* dX, int64_t M, int64_t N, int64_t K) {
  Map(dX, M, K).noalias() = CMap(dY, M, N) * CMap(W, N, K);
}
void gemm_dw(const float* dY, const float* X, float* dW, int64_t M, int64_t N, int64_t K) {
  Map(dW, N, K).noalias() = CMap(dY, M, N).transpose() * CMap(X, M, K);
}

void batched(const float* A, const float* B, float* C, int64_t batch, int64_t m, int64_t k, int64_t n) {
  EigenOmpBaseline::setNbThreads(1);
#pragma omp parallel for schedule(static)
  for (int64_t i = 0; i < batch; ++i)
    Map(C + i * m * n, m, n).noalias() = CMap(A + i * m * k, m, k) * CMap(B + i * k * n, k, n);
}

void layer_norm(const float* X, const float* gamma, const float* beta, float* Y, int64_t R, int64_t C) {
  CMap x(X, R, C);
  Map y(Y, R, C);
  auto g = CMap(gamma, 1, C).array();
  auto b = CMap(beta, 1, C).array();
#pragma omp parallel for schedule(static)
  for (int64_t r = 0; r < R; ++r) {
    auto row = x.row(r).array();
    float mu = row.mean();
    float var = (row - mu).square().mean();
    y.row(r).array() = (row - mu) * (1.f / std::sqrt(var + 1e-5f)) * g + b;
  }
}

void adamw(float* p, const float* g, float* m, float* v, int64_t n, float lr, float b1, float b2,
           float eps, float wd, int step) {
  const float c1 = 1.f / (1.f - std::pow(b1, float(step))), c2 = 1.f / (1.f - std::pow(b2, float(step)));
  Arr P(p, n), M(m, n), V(v, n);
  CArr G(g, n);
  M = b1 * M + (1 - b1) * G;
  V = b2 * V + (1 - b2) * G.square();
  P = P * (1 - lr * wd) - lr * (M * c1) / ((V * c2).sqrt() + eps);
}

void attention_fwd_bwd(const float* q, const float* k, const float* v, const float* dout, float* out,
                       float* dq, float* dk, float* dv, int64_t B, int64_t N, int64_t M, int64_t H,
                       int64_t D) {
  using Stride = EigenOmpBaseline::OuterStride<>;
  using SMap = EigenOmpBaseline::Map<Mat, 0, Stride>;
  using CSMap = EigenOmpBaseline::Map<const Mat, 0, Stride>;
  const int64_t C = H * D;
  const float scale = 1.f / std::sqrt(float(D));
  EigenOmpBaseline::setNbThreads(1);
#pragma omp parallel for schedule(static)
  for (int64_t bh = 0; bh < B * H; ++bh) {
    const int64_t b = bh / H, h = bh % H;
    CSMap Q(q + b * N * C + h * D, N, D, Stride(C)), K(k + b * M * C + h * D, M, D, Stride(C)),
        V(v + b * M * C + h * D, M, D, Stride(C)), dO(dout + b * N * C + h * D, N, D, Stride(C));
    SMap O(out + b * N * C + h * D, N, D, Stride(C)), dQ(dq + b * N * C + h * D, N, D, Stride(C)),
        dK(dk + b * M * C + h * D, M, D, Stride(C)), dV(dv + b * M * C + h * D, M, D, Stride(C));
    Mat S = (Q * K.transpose()) * scale;
    for (int64_t i = 0; i < N; ++i) {
      float mx = S.row(i).maxCoeff();
      S.row(i) = (S.row(i).array() - mx).exp();
      S.row(i) /= S.row(i).sum();
    }
    O.noalias() = S * V;
    dV.noalias() = S.transpose() * dO;
    Mat dP = dO * V.transpose();
    for (int64_t i = 0; i < N; ++i) {
      float dot = (dP.row(i).array() * S.row(i).array()).sum();
      dP.row(i) = (S.row(i).array() * (dP.row(i).array() - dot)) * scale;
    }
    dQ.noalias() = dP * K;
    dK.noalias() = dP.transpose() * Q;
  }
}

}  // namespace caslayout::cli::eigen_baseline
