#pragma once
// Single-threaded SGEMM kernels behind core/ops/matmul.h's gemm(), chosen at run
// time for the CPU the program runs on: AVX-512 (16-lane, 12×32 register tile),
// AVX2 + FMA (8-lane, 6×16 tile), or none ("generic": matmul.cpp keeps Eigen).
//
// Why our own: Eigen 3.4's GEMM leaves much of a core's FMA peak unused on the
// model's shapes (docs/performance.md has the figures per level).
// Goto-style: B is packed per 256-deep K chunk into panels of two vectors'
// width (a plain copy, or register transposes when B is given transposed, as a
// linear's weight is), A into row tiles, and a register tile broadcasts A's
// elements against two B vectors. x·Wᵀ with few rows (M ≤ 128; a batch-1 linear
// has M = 32) skips that: gemm_small_tb reads W in place and packs only xᵀ.
// β == 0 never reads C (it may hold garbage). Results equal Eigen's up to float
// rounding (another summation order).
//
// The level is picked once, before main(): the widest the CPU has, or the one
// named by the environment variable CASLAYOUT_KERNELS (avx512, avx2, generic or
// auto); a level the CPU lacks is refused with a message and exit status 2.
#include <cstdint>

namespace caslayout::gemm_kernels {

enum class Level { generic, avx2, avx512 };

// "generic", "avx2", "avx512".
const char* level_name(Level level);
// The level gemm() runs, and its name.
Level level();
const char* level_name();
// Whether this CPU (and this build: the kernels exist on x86-64 only) can run `level`.
bool cpu_supports(Level level);
// The widest level cpu_supports().
Level best_level();
// Switches the level for the whole process (tests, benchmarks); throws
// InternalError for a level the CPU lacks. Not to be called while another
// thread runs a GEMM.
void set_level(Level level);

// True when the level in use has kernels (not generic); otherwise gemm() below
// must not be called (matmul.cpp keeps Eigen).
bool available();
// Rows and columns of the level's register tile: thread splits of one product
// on these boundaries keep every tile whole. 16 × 32 for generic.
int tile_rows();
int tile_cols();

// C (M×N, ldc) = α·op(A)·op(B) + β·C [+ bias on every row], row-major, op(X) = Xᵀ
// when the flag is set: A is (M×K) or, transposed, (K×M) with leading dim lda;
// B is (K×N) or (N×K); bias: N floats or null (fused: no extra pass over C).
void gemm(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda,
          const float* B, int64_t ldb, float beta, float* C, int64_t ldc, const float* bias = nullptr);

// The small-M path gemm() takes for x·Wᵀ (no transpose of A, B transposed) when
// M is small, and the dot-product kernel it hands its last few rows: nothing of
// W packed. Same contract as gemm(); exposed so tests can check them at every M.
void gemm_small_tb(int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda, const float* B,
                   int64_t ldb, float beta, float* C, int64_t ldc, const float* bias = nullptr);
void gemm_dot_tb(int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda, const float* B,
                 int64_t ldb, float beta, float* C, int64_t ldc, const float* bias = nullptr);

// A register-only loop of `iterations` rounds of independent FMAs at the vector
// width of the level in use (CASLAYOUT_KERNELS=avx2 on an AVX-512 CPU: 8 lanes,
// the peak the AVX2 kernels can reach), or at the CPU's widest when the level in
// use is generic; returns the flops executed. Timed on every thread, it measures
// the FMA peak. 0 on a CPU without kernels.
double fma_loop(int64_t iterations);
// Lanes of that vector (16, 8, or 1 on a CPU without kernels).
int fma_lanes();

}  // namespace caslayout::gemm_kernels
