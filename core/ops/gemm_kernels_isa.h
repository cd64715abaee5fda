#pragma once
// The boundary between core/ops/gemm_kernels.cpp (the dispatcher, compiled with
// the project's flags) and the per-ISA kernel files gemm_kernels_avx2.cpp and
// gemm_kernels_avx512.cpp, each compiled with its own -m flags (core/CMakeLists.txt).
//
// Why the ISA files are so bare: a translation unit compiled with -mavx512f that
// instantiates an inline function or template other files use too
// (std::vector<float>::resize, std::min<long>, anything from <algorithm>) emits a
// weak copy of it compiled for AVX-512, and the linker may keep that copy for the
// whole program: on an AVX2-only CPU the program then dies of SIGILL in code
// that has nothing to do with the kernels. So the ISA files include only this
// header, <cstdint> and <immintrin.h> (whose intrinsics are always-inline and
// never emitted out of line), put every function in an anonymous namespace,
// use plain loops instead of std algorithms, and get their scratch memory from
// the dispatcher. The only names they export are the tables below (constant
// data: no code runs before the dispatcher has checked the CPU).
#include <cstdint>

namespace caslayout::gemm_kernels::isa {

// One kernel level. Every function follows gemm_kernels.h's contract; the
// `scratch` pointers are 64-byte aligned buffers of at least the floats the
// matching *_scratch function asked for, owned by the calling thread.
struct Table {
  const char* name;
  int tile_rows, tile_cols;  // register tile of the packed path (thread splits keep tiles whole)
  int64_t (*gemm_scratch)(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K);
  void (*gemm)(bool trans_a, bool trans_b, int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda,
               const float* B, int64_t ldb, float beta, float* C, int64_t ldc, const float* bias, float* scratch);
  int64_t (*small_tb_scratch)(int64_t M, int64_t K);
  void (*small_tb)(int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda, const float* B,
                   int64_t ldb, float beta, float* C, int64_t ldc, const float* bias, float* scratch);
  void (*dot_tb)(int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda, const float* B,
                 int64_t ldb, float beta, float* C, int64_t ldc, const float* bias);
  // A register-only loop of independent FMAs at this level's vector width
  // (the CPU's FMA peak); returns the flops it executed.
  double (*fma_loop)(int64_t iterations);
};

// Defined only when the build targets x86-64 (core/CMakeLists.txt leaves the files out elsewhere).
extern const Table kAvx512;
extern const Table kAvx2;

}  // namespace caslayout::gemm_kernels::isa
