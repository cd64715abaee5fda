// The generic copy of simd_ops_body.h (the project's flags) and the choice of
// copy (simd_ops.h).
#include "core/ops/simd_ops.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>

#define CASLAYOUT_SIMD_OPS_TABLE kGeneric
#define CASLAYOUT_SIMD_OPS_NAME "generic"
#include "core/ops/simd_ops_body.h"

namespace caslayout::simd_ops {

const isa::Table* table_of(gemm_kernels::Level level) {
  switch (level) {
    case gemm_kernels::Level::generic: return &isa::kGeneric;
#if defined(__x86_64__)
    case gemm_kernels::Level::avx512: return &isa::kAvx512;
    case gemm_kernels::Level::avx2: return &isa::kAvx2;
#else
    default: break;
#endif
  }
  return nullptr;
}

namespace {

// CASLAYOUT_SIMD_OPS=<level>: the row kernels' copy, whatever the GEMM level
// (A/B timings of the same binary: generic is the SSE2 code of an OFF build).
// Unset or "auto": follow the GEMM level. Read once, before main().
const isa::Table* table_from_env() {
  const char* env = std::getenv("CASLAYOUT_SIMD_OPS");
  if (!env || !*env || std::strcmp(env, "auto") == 0) return nullptr;
  for (gemm_kernels::Level l : {gemm_kernels::Level::avx512, gemm_kernels::Level::avx2, gemm_kernels::Level::generic}) {
    if (std::strcmp(env, gemm_kernels::level_name(l)) != 0) continue;
    if (gemm_kernels::cpu_supports(l)) return table_of(l);
    std::fprintf(stderr, "caslayout: CASLAYOUT_SIMD_OPS=%s, but this CPU (or build) cannot run it\n", env);
    std::exit(2);
  }
  std::fprintf(stderr, "caslayout: CASLAYOUT_SIMD_OPS=%s is not a level (avx512, avx2, generic or auto)\n", env);
  std::exit(2);
}
const isa::Table* const kFromEnv = table_from_env();

}  // namespace

const isa::Table& table() {
  if (kFromEnv) return *kFromEnv;
#if defined(__AVX2__)
  return isa::kGeneric;  // Eigen is at least AVX2 here: keep the native build's code
#else
  const isa::Table* t = table_of(gemm_kernels::level());
  return t ? *t : isa::kGeneric;
#endif
}

}  // namespace caslayout::simd_ops
