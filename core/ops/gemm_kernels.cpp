// The dispatcher of core/ops/gemm_kernels.h: picks the kernel level once from
// cpuid, owns the per-thread scratch memory, and forwards every call to the
// level's table (gemm_kernels_isa.h). Compiled with the project's flags only, so
// the std containers and algorithms used here are safe on every CPU.
#include "core/ops/gemm_kernels.h"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/allocator.h"
#include "core/cpu_features.h"
#include "core/error.h"
#include "core/ops/gemm_kernels_isa.h"

namespace caslayout::gemm_kernels {

namespace {

const isa::Table* table_of(Level level) {
#if defined(__x86_64__)
  switch (level) {
    case Level::avx512: return &isa::kAvx512;
    case Level::avx2: return &isa::kAvx2;
    case Level::generic: break;
  }
#else
  (void)level;
#endif
  return nullptr;
}

std::string supported_names() {
  std::string s;
  for (Level l : {Level::avx512, Level::avx2, Level::generic})
    if (cpu_supports(l)) s += std::string(s.empty() ? "" : ", ") + level_name(l);
  return s;
}

// The level CASLAYOUT_KERNELS names, or the best one. Runs before main() (see
// kLevelAtStartup), where nothing can catch an exception: a bad value ends the
// program with a message, as a bad flag would.
Level initial_level() {
  const char* env = std::getenv("CASLAYOUT_KERNELS");
  if (!env || !*env || std::strcmp(env, "auto") == 0) return best_level();
  for (Level l : {Level::avx512, Level::avx2, Level::generic}) {
    if (std::strcmp(env, level_name(l)) != 0) continue;
    if (cpu_supports(l)) return l;
    std::fprintf(stderr, "caslayout: CASLAYOUT_KERNELS=%s, but this CPU (or build) cannot run the %s kernels; "
                 "it supports: %s\n", env, env, supported_names().c_str());
    std::exit(2);
  }
  std::fprintf(stderr, "caslayout: CASLAYOUT_KERNELS=%s is not a kernel level (avx512, avx2, generic or auto)\n",
               env);
  std::exit(2);
}

std::atomic<int>& current_level() {
  static std::atomic<int> level{static_cast<int>(initial_level())};
  return level;
}

// Resolve the level at start-up, on the main thread: a refused CASLAYOUT_KERNELS
// then stops the program before it does any work, not inside a parallel region.
[[maybe_unused]] const int kLevelAtStartup = current_level().load();

const isa::Table* current_table() { return table_of(level()); }

// 64-byte aligned per-thread scratch that only grows (OpenMP keeps its threads,
// so steady-state calls never allocate).
float* scratch(int64_t floats) {
  thread_local std::vector<float> buf;
  return aligned_floats(buf, static_cast<size_t>(floats));
}

// C = β·C [+ bias] when the product itself is zero (K = 0 or α = 0).
void scale_only(int64_t M, int64_t N, float beta, float* C, int64_t ldc, const float* bias) {
  for (int64_t i = 0; i < M; ++i)
    for (int64_t j = 0; j < N; ++j)
      C[i * ldc + j] = (beta != 0.f ? beta * C[i * ldc + j] : 0.f) + (bias ? bias[j] : 0.f);
}

const isa::Table& checked_table() {
  const isa::Table* t = current_table();
  CL_CHECK(t, "gemm_kernels: called at level generic (matmul.cpp uses Eigen there)");
  return *t;
}

}  // namespace

const char* level_name(Level level) {
  switch (level) {
    case Level::avx512: return "avx512";
    case Level::avx2: return "avx2";
    case Level::generic: break;
  }
  return "generic";
}

Level level() { return static_cast<Level>(current_level().load(std::memory_order_relaxed)); }
const char* level_name() { return level_name(level()); }

bool cpu_supports(Level level) {
  switch (level) {
    case Level::generic: return true;
    case Level::avx2: return table_of(level) && cpu_features().avx2_fma;
    case Level::avx512: return table_of(level) && cpu_features().avx512;
  }
  return false;
}

Level best_level() {
  if (cpu_supports(Level::avx512)) return Level::avx512;
  if (cpu_supports(Level::avx2)) return Level::avx2;
  return Level::generic;
}

void set_level(Level level) {
  CL_CHECK(cpu_supports(level), "gemm_kernels::set_level: this CPU cannot run the ", level_name(level),
           " kernels (it supports: ", supported_names(), ")");
  current_level().store(static_cast<int>(level));
}

bool available() { return current_table() != nullptr; }

int tile_rows() {
  const isa::Table* t = current_table();
  return t ? t->tile_rows : 16;
}

int tile_cols() {
  const isa::Table* t = current_table();
  return t ? t->tile_cols : 32;
}

void gemm(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda,
          const float* B, int64_t ldb, float beta, float* C, int64_t ldc, const float* bias) {
  const isa::Table& t = checked_table();
  if (M <= 0 || N <= 0) return;
  if (K <= 0 || alpha == 0.f) return scale_only(M, N, beta, C, ldc, bias);
  t.gemm(trans_a, trans_b, M, N, K, alpha, A, lda, B, ldb, beta, C, ldc, bias,
         scratch(t.gemm_scratch(trans_a, trans_b, M, N, K)));
}

void gemm_small_tb(int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda, const float* B,
                   int64_t ldb, float beta, float* C, int64_t ldc, const float* bias) {
  const isa::Table& t = checked_table();
  if (M <= 0 || N <= 0) return;
  if (K <= 0 || alpha == 0.f) return scale_only(M, N, beta, C, ldc, bias);
  t.small_tb(M, N, K, alpha, A, lda, B, ldb, beta, C, ldc, bias, scratch(t.small_tb_scratch(M, K)));
}

void gemm_dot_tb(int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda, const float* B,
                 int64_t ldb, float beta, float* C, int64_t ldc, const float* bias) {
  const isa::Table& t = checked_table();
  if (M <= 0 || N <= 0) return;
  if (K <= 0 || alpha == 0.f) return scale_only(M, N, beta, C, ldc, bias);
  t.dot_tb(M, N, K, alpha, A, lda, B, ldb, beta, C, ldc, bias);
}

namespace {
// The level whose vector width fma_loop uses: the one in use, or the CPU's widest
// when the level in use is generic (Eigen then runs at the build's width).
Level fma_level() { return level() == Level::generic ? best_level() : level(); }
}  // namespace

double fma_loop(int64_t iterations) {
  const isa::Table* t = table_of(fma_level());
  return t ? t->fma_loop(iterations) : 0.0;
}

int fma_lanes() {
  switch (fma_level()) {
    case Level::avx512: return 16;
    case Level::avx2: return 8;
    case Level::generic: break;
  }
  return 1;
}

}  // namespace caslayout::gemm_kernels
