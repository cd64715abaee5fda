#pragma once
// Embedding lookup: rows of a (V, C) weight picked by integer ids. The backward
// scatter-adds dy rows into the picked weight rows (repeated ids accumulate).
#include "core/index_tensor.h"
#include "core/var.h"

namespace caslayout {

// weight: (V, C), ids: (...) with ≤ 3 dims, every id in [0, V) -> (..., C)
Var embedding(const Var& weight, const IndexTensor& ids);

}  // namespace caslayout
