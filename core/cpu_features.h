#pragma once
// What the CPU the program runs on can execute (not what the build targets):
// the GEMM kernels pick their level from it at run time (core/ops/gemm_kernels.h).
#include <string>

namespace caslayout {

struct CpuFeatures {
  bool avx2_fma = false;  // AVX2 and FMA, with the OS saving ymm state
  bool avx512 = false;    // AVX-512 F, DQ, BW and VL, with the OS saving zmm state
  std::string brand;      // cpuid brand string, "" when unknown
};

// Detected once; the same answer for every caller.
const CpuFeatures& cpu_features();

}  // namespace caslayout
