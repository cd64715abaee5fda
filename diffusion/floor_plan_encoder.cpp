#include "diffusion/floor_plan_encoder.h"

#include "core/error.h"
#include "core/ops/elementwise.h"
#include "nn/positional.h"

namespace caslayout::diffusion {

FloorPlanEncoder::FloorPlanEncoder(int64_t resolution, int64_t patch, int64_t width, Rng& rng)
    : resolution_(resolution), patch_(patch), grid_(resolution / patch), width_(width),
      embed_({patch * patch, width, width}, nn::Activation::Gelu, rng) {
  CL_CHECK(resolution % patch == 0 && width % 4 == 0, "FloorPlanEncoder: resolution ", resolution,
           " patch ", patch, " width ", width);
  register_module("embed", embed_);
  // Row code in the first half of the channels, column code in the second.
  Tensor rows = nn::slot_positional_code(grid_, width / 2, 1e4);
  pos_ = Tensor({grid_ * grid_, width});
  for (int64_t r = 0; r < grid_; ++r)
    for (int64_t c = 0; c < grid_; ++c) {
      float* dst = pos_.data() + (r * grid_ + c) * width;
      std::copy(rows.data() + r * (width / 2), rows.data() + (r + 1) * (width / 2), dst);
      std::copy(rows.data() + c * (width / 2), rows.data() + (c + 1) * (width / 2), dst + width / 2);
    }
}

Var FloorPlanEncoder::forward(const Tensor& mask) const {
  CL_CHECK(mask.ndim() == 3 && mask.size(1) == resolution_ && mask.size(2) == resolution_,
           "FloorPlanEncoder: mask ", mask.shape().str(), ", expected (B, ", resolution_, ", ", resolution_, ")");
  const int64_t B = mask.size(0), P = patch_, G = grid_, R = resolution_;
  // Patchify the constant input: (B, R, R) -> (B, G·G, P·P). No gradient flows to a mask.
  Tensor patches({B, G * G, P * P});
  for (int64_t b = 0; b < B; ++b)
    for (int64_t gy = 0; gy < G; ++gy)
      for (int64_t gx = 0; gx < G; ++gx) {
        float* dst = patches.data() + ((b * G + gy) * G + gx) * P * P;
        for (int64_t py = 0; py < P; ++py) {
          const float* src = mask.data() + (b * R + gy * P + py) * R + gx * P;
          std::copy(src, src + P, dst + py * P);
        }
      }
  return add(embed_.forward(Var(patches)), Var(pos_));
}

std::string FloorPlanEncoder::type_name() const {
  return "FloorPlanEncoder(" + std::to_string(resolution_) + "² mask, " + std::to_string(patch_) + "² patches -> " +
         std::to_string(grid_ * grid_) + " tokens × " + std::to_string(width_) + ")";
}

}  // namespace caslayout::diffusion
