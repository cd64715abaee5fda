#pragma once
// Multi-layer perceptron: Linear layers "layers.0", "layers.1", ... with an
// activation between consecutive layers (and after the last one only if asked).
// Used for the token encoders (e.g. E_box = MLP(8 -> 128 -> 128), docs/design/cascade.md §2).
#include <cstdint>
#include <vector>

#include "core/rng.h"
#include "nn/activation.h"
#include "nn/linear.h"
#include "nn/module.h"

namespace caslayout::nn {

class Mlp : public Module {
 public:
  // widths = {in, hidden..., out}, at least 2 entries.
  Mlp(const std::vector<int64_t>& widths, Activation act, Rng& rng, bool activate_last = false,
      bool bias = true);
  // x: (..., widths.front()) -> (..., widths.back())
  Var forward(const Var& x) const;
  std::string type_name() const override;

 private:
  std::vector<int64_t> widths_;
  Activation act_;
  bool activate_last_;
  ModuleList<Linear> layers_;
};

}  // namespace caslayout::nn
