#pragma once
// The row kernels of the hot non-GEMM ops (simd_ops_isa.h), at the width the
// CPU runs. A native build (Eigen compiled for AVX2 or wider) always uses its
// own copy, built with the project's flags: the same code and bits as before the
// per-ISA copies existed. A build without -march=native (Eigen SSE2-only) uses
// the copy of the GEMM kernels' level (core/ops/gemm_kernels.h: the CPU's widest,
// or CASLAYOUT_KERNELS=<level>), so one portable binary runs these loops at the
// CPU's width. CASLAYOUT_SIMD_OPS=<level> overrides both (simd_ops.cpp).
#include "core/ops/gemm_kernels.h"
#include "core/ops/simd_ops_isa.h"

namespace caslayout::simd_ops {

// The table the ops use now.
const isa::Table& table();
// The copy compiled for `level` (generic: the project's flags), or null when this
// build has none (not x86-64). For tests, which check every level against generic.
const isa::Table* table_of(gemm_kernels::Level level);

}  // namespace caslayout::simd_ops
