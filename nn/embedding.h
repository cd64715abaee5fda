#pragma once
// Embedding table: parameter "weight" (num, dim) drawn N(0, 1) as in
// torch.nn.Embedding; forward picks rows by integer id.
#include <cstdint>

#include "core/index_tensor.h"
#include "core/rng.h"
#include "nn/module.h"

namespace caslayout::nn {

class Embedding : public Module {
 public:
  Embedding(int64_t num, int64_t dim, Rng& rng);
  // ids: (...) with every id in [0, num) -> (..., dim)
  Var forward(const IndexTensor& ids) const;
  std::string type_name() const override;
  const Var& weight() const { return weight_; }

 private:
  int64_t num_, dim_;
  Var weight_;
};

}  // namespace caslayout::nn
