// The raw gemm() / gemm_bias() of core/ops/matmul.h: one product split over
// threads, each part run by the serial kernel (core/ops/gemm_kernels, or Eigen on
// a CPU without one). Two ways to split:
// - by output rows or columns (most products): threads never share an output;
// - over K, the reduction dimension, when K is much larger than the output (the
//   weight gradient dYᵀ·X, whose K is the batch): a row split would make every
//   thread pack all of the K×N operand and stream all of it from memory, so each
//   thread instead takes a slice of K, writes a partial product, and the partials
//   are summed into C after a barrier.
// Both splits are static (boundaries depend on the shape and the thread count
// only), so a product gives the same bits on every run with the same threads.
#include <algorithm>
#include <vector>

#include "core/allocator.h"
#include "core/ops/gemm_kernels.h"
#include "core/ops/matmul.h"
#include "core/pair_thread.h"
#include "core/parallel.h"

namespace caslayout {

namespace {

using Stride = Eigen::OuterStride<>;
using CMap = Eigen::Map<const RowMatrix, 0, Stride>;
using MMap = Eigen::Map<RowMatrix, 0, Stride>;

// The operands of one product, as gemm() takes them.
struct Product {
  bool ta, tb;
  int64_t M, N, K;
  float alpha;
  const float* A;
  int64_t lda;
  const float* B;
  int64_t ldb;
  float beta;
  float* C;
  int64_t ldc;
  const float* bias;
};

// Eigen fallback of gemm_block: C = alpha op(A) op(B) + beta C [+ bias], m×n×K.
void eigen_block(bool ta, bool tb, int64_t m, int64_t n, int64_t K, float alpha, const float* A, int64_t lda,
                 const float* B, int64_t ldb, float beta, float* C, int64_t ldc, const float* bias) {
  MMap c(C, m, n, Stride(ldc));
  if (bias) {
    // Bias first, then accumulate the product onto it.
    Eigen::Map<const Eigen::RowVectorXf> bv(bias, n);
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
  if (!ta && !tb) run(CMap(A, m, K, Stride(lda)), CMap(B, K, n, Stride(ldb)));
  else if (!ta && tb) run(CMap(A, m, K, Stride(lda)), CMap(B, n, K, Stride(ldb)).transpose());
  else if (ta && !tb) run(CMap(A, K, m, Stride(lda)).transpose(), CMap(B, K, n, Stride(ldb)));
  else run(CMap(A, K, m, Stride(lda)).transpose(), CMap(B, n, K, Stride(ldb)).transpose());
}

// C[r0:r1, c0:c1] = alpha op(A)[r0:r1, k0:k1] op(B)[k0:k1, c0:c1] + beta C[...] [+ bias[c0:c1]
// on every row], single-threaded; C points at element (0, 0) of the full output.
void gemm_block(const Product& p, int64_t r0, int64_t r1, int64_t c0, int64_t c1, int64_t k0, int64_t k1,
                float* C, int64_t ldc, float beta, const float* bias) {
  const int64_t m = r1 - r0, n = c1 - c0, k = k1 - k0;
  if (m <= 0 || n <= 0) return;
  // op(A) rows r0..r1, columns k0..k1: stored rows (no transpose) or stored columns (transpose).
  const float* a = p.ta ? p.A + k0 * p.lda + r0 : p.A + r0 * p.lda + k0;
  const float* b = p.tb ? p.B + c0 * p.ldb + k0 : p.B + k0 * p.ldb + c0;
  float* c = C + r0 * ldc + c0;
  const float* bs = bias ? bias + c0 : nullptr;
  if (gemm_kernels::available())
    gemm_kernels::gemm(p.ta, p.tb, m, n, k, p.alpha, a, p.lda, b, p.ldb, beta, c, ldc, bs);
  else
    eigen_block(p.ta, p.tb, m, n, k, p.alpha, a, p.lda, b, p.ldb, beta, c, ldc, bs);
}

// Splits the larger output dim: each thread packs its share of one operand and
// all of the other (rows: all of B, K×N; columns: all of A, M×K), so the
// duplicated packing is the smaller one.
void gemm_split_output(const Product& p, int threads) {
  const bool by_rows = p.M >= p.N;
  const int64_t extent = by_rows ? p.M : p.N;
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
    if (by_rows) gemm_block(p, b, e, 0, p.N, 0, p.K, p.C, p.ldc, p.beta, p.bias);
    else gemm_block(p, 0, p.M, b, e, 0, p.K, p.C, p.ldc, p.beta, p.bias);
  }
}

// Partials of the K split: (threads − 1) M×N blocks, owned by the calling thread
// (64-byte aligned; grows only, so a training loop allocates once).
float* split_k_partials(int64_t floats) {
  thread_local std::vector<float> buf;
  return aligned_floats(buf, static_cast<size_t>(floats));
}

// Thread t computes K slice t: thread 0 into C (with β and the bias), the others
// into their partial (β = 0); after the barrier every thread adds the partials
// into its share of C's rows, in thread order.
void gemm_split_k(const Product& p, int threads) {
  const int parts = static_cast<int>(std::min<int64_t>(threads, p.K));
  const int64_t mn = p.M * p.N;
  float* partials = split_k_partials(mn * (parts - 1));
#pragma omp parallel num_threads(parts)
  {
    const int t = omp_get_thread_num();
    const int64_t k0 = p.K * t / parts, k1 = p.K * (t + 1) / parts;
    if (t == 0) gemm_block(p, 0, p.M, 0, p.N, k0, k1, p.C, p.ldc, p.beta, p.bias);
    else gemm_block(p, 0, p.M, 0, p.N, k0, k1, partials + (t - 1) * mn, p.N, 0.f, nullptr);
#pragma omp barrier
    const int64_t r0 = p.M * t / parts, r1 = p.M * (t + 1) / parts;
    for (int s = 0; s < parts - 1; ++s) {
      const float* part = partials + s * mn;
      for (int64_t i = r0; i < r1; ++i) {
        float* c = p.C + i * p.ldc;
        const float* q = part + i * p.N;
        for (int64_t j = 0; j < p.N; ++j) c[j] += q[j];
      }
    }
  }
}

// Inside a SerialRegion (batch-1 sampling), split the output columns in two
// halves, one on core/pair_thread.h's helper: the split lands on a register
// tile's column boundary and every output element is computed by the same
// kernel with the same summation order as without the split (both the packed
// and the small-M paths treat columns independently), so the result has the
// same bits as the serial product.
void gemm_pair_columns(const Product& p) {
  const int64_t q = gemm_kernels::tile_cols();
  const int64_t mid = (p.N / 2 + q - 1) / q * q;
  auto half = [&](int which) {
    if (which == 0) gemm_block(p, 0, p.M, 0, mid, 0, p.K, p.C, p.ldc, p.beta, p.bias);
    else gemm_block(p, 0, p.M, mid, p.N, 0, p.K, p.C, p.ldc, p.beta, p.bias);
  };
  run_pair(half);
}

// Split over K when K is at least this many times the larger output dim: the
// row split then duplicates the packing and the memory stream of a K×N operand
// that outweighs the (parts − 1)·M·N partials the K split writes and sums ...
constexpr int64_t kSplitKRatio = 2;
// ... and when the partials stay small (16 MiB in all).
constexpr int64_t kSplitKMaxPartial = int64_t{1} << 22;
// The pair split pays from about 1 µs of work (a hand-off costs a fraction of a µs;
// an M = 1 product of a 128×128 weight, 32 kFLOP, streams 64 KiB).
constexpr double kPairMinFlops = 3.0e4;

}  // namespace

GemmSplit gemm_split(int64_t M, int64_t N, int64_t K, int threads) {
  // (Our kernels only: Eigen's blocking depends on N, so its halves could round
  // differently from the whole.)
  if (threads <= 1 && gemm_kernels::available() && N >= 2 * gemm_kernels::tile_cols() &&
      2.0 * M * N * K >= kPairMinFlops && pair_available())
    return GemmSplit::pair;
  // Below ~1 MFLOP a fork/join costs more than it saves.
  if (threads <= 1 || omp_in_parallel() || 2.0 * M * N * K < 1.0e6) return GemmSplit::serial;
  if (K >= kSplitKRatio * std::max(M, N) && M * N * (threads - 1) <= kSplitKMaxPartial) return GemmSplit::k;
  return GemmSplit::output;
}

void gemm(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A,
          int64_t lda, const float* B, int64_t ldb, float beta, float* C, int64_t ldc,
          bool allow_threads) {
  gemm_bias(trans_a, trans_b, M, N, K, alpha, A, lda, B, ldb, beta, C, ldc, nullptr, allow_threads);
}

void gemm_bias(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A,
               int64_t lda, const float* B, int64_t ldb, float beta, float* C, int64_t ldc, const float* bias,
               bool allow_threads) {
  const Product p{trans_a, trans_b, M, N, K, alpha, A, lda, B, ldb, beta, C, ldc, bias};
  if (M <= 0 || N <= 0) return;
  const int threads = allow_threads ? num_threads() : 1;
  switch (allow_threads ? gemm_split(M, N, K, threads) : GemmSplit::serial) {
    case GemmSplit::serial: return gemm_block(p, 0, M, 0, N, 0, K, C, ldc, beta, bias);
    case GemmSplit::pair: return gemm_pair_columns(p);
    case GemmSplit::output: return gemm_split_output(p, threads);
    case GemmSplit::k: return gemm_split_k(p, threads);
  }
}

}  // namespace caslayout
