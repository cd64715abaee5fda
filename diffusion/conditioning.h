#pragma once
// Partial-layout (completion) conditioning as an xt hook of the samplers
// (docs/design/samplers.md §7). Known coordinates M with clean values y:
//  - HeldClean (§7 a, the paper's way, for models trained with random masking):
//    x[M] = y at every state change, so known entries enter the network as clean
//    conditions and only the unknown entries evolve. Works with every sampler.
//  - Replace (§7 b, RePaint-style, for unconditional models): after every state
//    change landing at level (α_j, σ_j), x[M] = α_j y + σ_j e; after the final update
//    x[M] = y. e is one fixed draw per run (recommended for DPM-Solver++/UniPC) or a
//    fresh draw at every projection. Combine with SamplerConfig::resample_count for
//    RePaint resampling (DDPM/DDIM). The sampler calls the hook after the UniPC
//    corrector as well, so known values are re-applied there (§6.4).
//
// Noise draws are fills of the whole state (numel values), of which only the known
// entries are used: draws stay aligned with the state layout, which keeps runs
// reproducible and lets the Gaussian test bed propagate exact moments.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "diffusion/sampler.h"
#include "diffusion/sampler_random.h"

namespace caslayout::diffusion {

enum class ConditioningMode { HeldClean, Replace };
enum class ReplaceNoise { Fixed, Fresh };

template <typename S>
class PartialConditioning {
 public:
  // known_mask: numel flags (nonzero = known); values: numel clean values (read only
  // where known). rng is required for Replace and must outlive the object.
  PartialConditioning(ConditioningMode mode, const std::vector<uint8_t>& known_mask,
                      std::vector<S> values, ReplaceNoise noise = ReplaceNoise::Fixed,
                      RandomSource* rng = nullptr);

  void apply(S* x, const XtInfo& info);
  // The hook to put in SamplerHooks::xt; refers to this object.
  XtHook<S> hook() {
    return [this](S* x, const XtInfo& info) { apply(x, info); };
  }
  const std::vector<size_t>& known_indices() const { return known_; }
  size_t numel() const { return values_.size(); }

 private:
  ConditioningMode mode_;
  ReplaceNoise noise_mode_;
  RandomSource* rng_;
  std::vector<size_t> known_;
  std::vector<S> values_;
  std::vector<S> e_;  // numel; used at known entries
};

extern template class PartialConditioning<float>;
extern template class PartialConditioning<double>;

}  // namespace caslayout::diffusion
