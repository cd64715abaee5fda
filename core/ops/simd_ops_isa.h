#pragma once
// The row kernels of the non-GEMM hot ops (attention's softmax, GELU, the
// LayerNorm forward), compiled once per instruction set: simd_ops_body.h holds
// the code, and simd_ops_avx512.cpp / simd_ops_avx2.cpp / simd_ops.cpp include it
// with their own -m flags (core/CMakeLists.txt). Why: in a build without
// -march=native Eigen's elementwise code is SSE2 (4 lanes), and these loops were
// most of what such a build lost against the native one (docs/performance.md,
// session 15). core/ops/simd_ops.h picks the table.
#include <cstdint>

namespace caslayout::simd_ops::isa {

struct Table {
  const char* name;
  // row (n floats) = softmax(row).
  void (*softmax_row)(float* row, int64_t n);
  // The same over the keys with keep[j] != 0 (keep is 0 or 1); the others, and a
  // row with no key kept, end exactly 0.
  void (*masked_softmax_row)(float* row, const float* keep, int64_t n);
  // y = x·Φ(x) over n floats.
  void (*gelu_forward)(const float* x, float* y, int64_t n);
  // dx = (or +=, when !assign) dy·(Φ(x) + x·φ(x)).
  void (*gelu_backward)(const float* x, const float* dy, float* dx, int64_t n, bool assign);
  // One row of c floats: y = (x − mean)·rstd [·gamma] [+ beta]; gamma, beta may be null.
  void (*layer_norm_row)(float* y, float* mean, float* rstd, const float* x, const float* gamma,
                         const float* beta, int64_t c, float eps);
};

// kGeneric is simd_ops.cpp's copy (the project's flags); the other two exist only
// when the build targets x86-64 (core/CMakeLists.txt leaves their files out elsewhere).
extern const Table kGeneric;
extern const Table kAvx512;
extern const Table kAvx2;

}  // namespace caslayout::simd_ops::isa
