// simd_ops_body.h for AVX2 + FMA (compiled with -mavx2 -mfma, core/CMakeLists.txt).
#define Eigen caslayout_eigen_avx2  // see simd_ops_body.h
#define CASLAYOUT_SIMD_OPS_TABLE kAvx2
#define CASLAYOUT_SIMD_OPS_NAME "avx2"
#include "core/ops/simd_ops_body.h"
