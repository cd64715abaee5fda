#pragma once
// StageSpec: what distinguishes the four CasLayout stages, as data (STYLE B6).
// The same denoiser code, trainer and sampler run every stage from its spec;
// no other file asks "which stage is this?".
#include <string>
#include <vector>

#include "diffusion/fields.h"

namespace caslayout::diffusion {

enum class StageId { Type, Property, RelationLatent, Box };
constexpr int kNumStages = 4;

// Cross-attention contexts a block attends to, in order.
enum class Context { FloorPlan, RelLatent };

struct StageSpec {
  StageId id = StageId::Type;
  std::string name;             // "type", "property", "relation_latent", "box"
  FieldSet noised;              // diffused and predicted (ε)
  FieldSet given;               // ground truth in training, previous stage's output at inference
  FieldSet zeroed;              // not known yet: zero placeholders
  FieldSet encoded;             // fields the token encoders read (given ∪ noised, minus unused)
  std::vector<Context> cross;   // e.g. {FloorPlan} or {RelLatent, FloorPlan}
  bool arch_obb_recon = true;   // auxiliary L_rc head (every stage, docs/design/cascade.md §4)
  // S1 denoises furniture and padding slots only; later stages see only real
  // furniture (None slots were dropped after S1).
  bool noise_padding_slots = false;
};

// The four stages of docs/design/cascade.md §1.
const StageSpec& stage_spec(StageId id);
// By name ("type", "property", "relation_latent", "box"); throws InputError
// listing the valid names otherwise.
const StageSpec& stage_spec_by_name(const std::string& name);
const std::vector<StageId>& all_stages();
const char* stage_name(StageId id);

// Number of ε channels a stage predicts per slot.
int noised_width(const StageSpec& spec, int vocab_size);

}  // namespace caslayout::diffusion
