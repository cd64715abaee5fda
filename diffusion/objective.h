#pragma once
// The pure-math part of the diffusion training objective (docs/design/cascade.md §4,
// docs/design/samplers.md §3): for a batch of clean targets x0 (flattened [B, ...], `sample_size` values per
// sample) draw one training index t per sample and the noise, build x_t with the
// known / conditioning coordinates held clean, and return the regression target
// (ε, x0 or v) with its per-element loss weight. The masked-MSE autograd op of
// core consumes (prediction, target, weight); nothing here depends on autograd.
//
// Per-element masks (numel flags, nonzero = true; an empty mask means all true for
// `noised` and `valid`, all false for `kept`):
//  - noised: the coordinate belongs to a field the stage diffuses (given fields and
//    zero placeholders are 0);
//  - valid:  the coordinate belongs to a slot that carries loss (padding slots of
//    later stages are 0; S1 marks its padding slots valid, their target is None);
//  - kept:   completion masking, the coordinate is known and kept as a clean condition.
// A coordinate is noised, and weighted in the loss, iff noised && valid && !kept;
// every other coordinate of x_t equals x0 and has weight 0.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "diffusion/sampler_config.h"
#include "diffusion/sampler_random.h"
#include "diffusion/schedule.h"

namespace caslayout::diffusion {

struct ObjectiveConfig {
  PredictionType prediction = PredictionType::Epsilon;
  // Training indices are drawn uniformly from [t_min, num_train_steps). InstructScene
  // uses t_min = 1 (t = 0 never trained, docs/design/samplers.md §3 [Q]); we default to 0.
  int t_min = 0;
  // t_power p ≥ 1: t = t_min + ⌊(T − t_min) u^p⌋ with u uniform on [0, 1), so that the
  // low-noise levels, where a layout's last centimetres are decided, get more of the
  // training (p = 2: 16 % of the draws below t = 25 against 2.5 %). p = 1 is the
  // uniform draw, bit for bit (docs/training.md, "Session 13").
  double t_power = 1.0;
};

struct ObjectiveMasks {
  std::vector<uint8_t> noised, valid, kept;
};

template <typename S>
struct ObjectiveBatch {
  std::vector<int> t;         // [B] training index per sample
  std::vector<S> noise;       // [numel] ε (0 where not noised)
  std::vector<S> x_t;         // [numel] network input
  std::vector<S> target;      // [numel] regression target (0 where the weight is 0)
  std::vector<S> weight;      // [numel] 1 where the element enters the loss, else 0
  size_t weighted_count = 0;  // number of weight-1 elements
};

// One training index of [t_min, T) (ObjectiveConfig::t_power); one uniform_index draw.
int draw_training_index(const ObjectiveConfig& config, int num_train, RandomSource& rng);

// The config with t_min 0 and t_power 1, so that the index drawn is the source's
// uniform_index(T) itself: for callers that fix t through their RandomSource (the
// x0 probe of train/latent_probe.cpp), whatever law the run trained with.
ObjectiveConfig fixed_time_objective(ObjectiveConfig config);

// Throws InputError on a bad config (t_min outside [0, T), t_power outside [1, 100]),
// CL_CHECK on size mismatches.
// Draws, in order: B training indices, then numel normals (one fill).
template <typename S>
void make_training_batch(const Schedule& schedule, const ObjectiveConfig& config, const S* x0,
                         size_t batch, size_t sample_size, const ObjectiveMasks& masks,
                         RandomSource& rng, ObjectiveBatch<S>* out);

// The target for given x0, ε at level: ε, x0 or v = α ε - σ x0.
template <typename S>
S objective_target(PredictionType prediction, const Level& level, S x0, S eps) {
  switch (prediction) {
    case PredictionType::Epsilon:
      return eps;
    case PredictionType::X0:
      return x0;
    case PredictionType::V:
      return S(level.alpha) * eps - S(level.sigma) * x0;
  }
  return eps;
}

}  // namespace caslayout::diffusion
