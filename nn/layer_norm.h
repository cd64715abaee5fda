#pragma once
// LayerNorm over the last dim on the fused core op. With affine: parameters
// "weight" (ones) and "bias" (zeros), as torch.nn.LayerNorm; without: plain
// normalisation (the form AdaLN modulates).
#include <cstdint>

#include "nn/module.h"

namespace caslayout::nn {

class LayerNorm : public Module {
 public:
  explicit LayerNorm(int64_t dim, bool affine = true, float eps = 1e-5f);
  // x: (..., dim) -> same shape
  Var forward(const Var& x) const;
  std::string type_name() const override;
  int64_t dim() const { return dim_; }

 private:
  int64_t dim_;
  float eps_;
  Var weight_, bias_;
};

}  // namespace caslayout::nn
