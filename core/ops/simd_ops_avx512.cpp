// simd_ops_body.h for AVX-512 (compiled with -mavx512f ..., core/CMakeLists.txt).
#define Eigen caslayout_eigen_avx512  // see simd_ops_body.h
#define CASLAYOUT_SIMD_OPS_TABLE kAvx512
#define CASLAYOUT_SIMD_OPS_NAME "avx512"
#include "core/ops/simd_ops_body.h"
