#pragma once
// Linear layer y = x·Wᵀ + b on the core linear op (one Eigen GEMM, bias fused).
// Parameters: "weight" (out, in) and, unless bias is off, "bias" (out); both
// start U(±1/sqrt(in)) as in torch.nn.Linear.
#include <cstdint>

#include "core/rng.h"
#include "nn/module.h"

namespace caslayout::nn {

class Linear : public Module {
 public:
  Linear(int64_t in, int64_t out, Rng& rng, bool bias = true);
  // x: (..., in) -> (..., out)
  Var forward(const Var& x) const;
  std::string type_name() const override;

  int64_t in_features() const { return in_; }
  int64_t out_features() const { return out_; }
  const Var& weight() const { return weight_; }
  const Var& bias() const { return bias_; }  // undefined without bias

 private:
  int64_t in_, out_;
  Var weight_, bias_;
};

}  // namespace caslayout::nn
