#pragma once
// Floor-plan encoder (docs/design/cascade.md §3 [PROP]): a binary R×R mask (64×64 by default;
// 1 = floor) cut into P×P patches, each patch's pixels embedded by an MLP
// (P² -> C -> C, GELU), plus a fixed 2-D sinusoidal code of the patch's row and
// column: (R/P)² context tokens of width C (64 tokens for R = 64, P = 8).
#include "core/rng.h"
#include "nn/mlp.h"
#include "nn/module.h"

namespace caslayout::diffusion {

class FloorPlanEncoder : public nn::Module {
 public:
  FloorPlanEncoder(int64_t resolution, int64_t patch, int64_t width, Rng& rng);
  // mask: (B, R, R) in {0, 1} -> (B, M = (R/P)², C)
  Var forward(const Tensor& mask) const;
  int64_t num_tokens() const { return grid_ * grid_; }
  std::string type_name() const override;

 private:
  int64_t resolution_, patch_, grid_, width_;
  nn::Mlp embed_;
  Tensor pos_;  // (M, C) constant 2-D code
};

}  // namespace caslayout::diffusion
