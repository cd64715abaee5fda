#pragma once
// From a batch to one stage's network input and regression targets, driven by
// the StageSpec alone (docs/design/cascade.md §1, §4, §8):
//  - noised fields: x_t = α x0 + σ ε on the coordinates that carry loss, x0
//    held clean elsewhere (diffusion/objective.h);
//  - given fields: ground truth; zero placeholders: 0, except on building
//    elements (their OBB is always known) and on completion-kept furniture
//    (their attributes replace the placeholders, docs/design/cascade.md §8);
//  - targets: ε (or x0 / v) with a per-element weight, the number of valid slots
//    (the IS normalisation: squared errors summed over a slot's channels, divided
//    by the slots), and the architectural OBBs for L_rc.
// Which slots carry loss:
//  - a spec with noise_padding_slots (S1): furniture and padding slots, never
//    building elements (their type is given);
//  - otherwise: furniture; for fields that are not element attributes (the
//    relation latent, which every graph node has) building elements too, since
//    their latents are unknown until S3 generates them;
//  - feat only where the slot has a feature code; never completion-kept slots.
#include <cstdint>

#include "data/batch.h"
#include "diffusion/denoiser.h"
#include "diffusion/objective.h"
#include "diffusion/sampler_random.h"
#include "diffusion/schedule.h"
#include "diffusion/stage_spec.h"

namespace caslayout::train {

struct StageTargets {
  diffusion::DenoiserInput input;
  Tensor target;        // (B, N, W) regression target, W = noised width (Field order)
  Tensor weight;        // (B, N, W) 1 where the element enters the loss
  Tensor x_t;           // (B, N, W) the noised block the network saw (x0 where not noised)
  int64_t valid_slots = 0;
  Tensor arch_target;   // (B, N, 8) (s3, t3, cos, sin) of building elements
  Tensor arch_mask;     // (B, N) 1 on building-element slots
  int64_t arch_count = 0;
  std::vector<int> t;   // training index per sample
};

struct StageObjective {
  const diffusion::Schedule* schedule = nullptr;
  diffusion::ObjectiveConfig objective;
  diffusion::TimeInput time_input = diffusion::TimeInput::Index;
  float size_weight = 1.f;  // multiplies the loss weight of the noised size channels
};

// Offset of field f's channels in the noised block (Field order), or -1 when f is not noised.
int noised_offset(const diffusion::StageSpec& spec, diffusion::Field f, int vocab_size);

// True for the fields a building element has of its own (type and OBB), which are
// given and never noised; false for feat (furniture only) and the relation latent.
bool element_attribute(diffusion::Field f);

// rel_latent: (B, N, 32) relation latents in slot order, required when the spec
// encodes them (a given field keeps the Var, so gradients reach its producer; a
// noised one is used as the clean target x0). Draws t and ε from `noise`.
StageTargets make_stage_targets(const diffusion::StageSpec& spec, const data::NodeBatch& nb, int vocab_size,
                                const StageObjective& obj, const Var& rel_latent, diffusion::RandomSource& noise);

}  // namespace caslayout::train
