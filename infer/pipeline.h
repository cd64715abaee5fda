#pragma once
// The cascaded sampler: S1 type -> S2 property -> S3 relation latent -> S4 box
// (docs/design/cascade.md §1, §9), any contiguous subset, any sampler preset, batched.
//  - Each stage runs the sampler over its noised fields on the slots that take
//    part; everything known (building elements, kept attributes, latents from a
//    graph) is held clean (diffusion/conditioning.h, HeldClean) and copied into the
//    outputs exactly. Other fields are given (the previous stage's output) or zero
//    placeholders, filled in for elements and kept objects as in training.
//  - The floor-plan (and, for S4, relation-latent) context K/V are computed once per
//    stage run (StageDenoiser::encode_context(input, true)).
//  - Stages 2-4 run the network on the slots up to the batch's last real node (the
//    padding behind it is key-masked): PipelineOptions::trim_padding.
//  - After S1 the type one-hots are decoded by argmax (over the furniture classes and
//    None: a slot never becomes a wall/door/window), None slots are dropped and the
//    slots re-packed (elements, objects, padding). Feature codes are sampled only when
//    S2 was trained with them, and are used only for retrieval. S3's output x std + mean
//    is what S4 reads. Boxes are decoded with the checkpoint's normaliser.
//  - A stage with nothing to generate (e.g. S1 and S2 of rearrangement) is skipped.
//  - Sample k draws its noise from its own generator (seed, k), so a sample does not
//    depend on the batch it was drawn in (up to float summation order).
//  - Graph requests: after S2, objects joined by symmetry edges take one size and set
//    of feature codes (symmetry_ties); after decoding, relation refinement moves the
//    furniture towards the graph's edges (refine; infer/relation_refine.h).
#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "data/layout.h"
#include "diffusion/sampler_config.h"
#include "diffusion/stage_spec.h"
#include "infer/model_set.h"
#include "infer/relation_refine.h"
#include "infer/scene_request.h"
#include "relation/extract.h"

namespace caslayout::infer {

struct PipelineOptions {
  diffusion::SamplerConfig sampler = diffusion::sampler_preset("unipc");
  // The box stage's own sampler, when set (`--box-sampler`): S1 resolves its one-hot classes
  // best with an ODE solver, while S4 may do better with a stochastic one (docs/training.md,
  // "Session 15" has the measurements of both).
  std::optional<diffusion::SamplerConfig> box_sampler;
  uint64_t seed = 0;
  int batch = 16;
  diffusion::StageId first = diffusion::StageId::Type;
  diffusion::StageId last = diffusion::StageId::Box;
  // Clip x0̂ after every network evaluation: to [-1, 1] (every field but the latents is
  // scaled there) and the standardised S3 latents to [-latent_clip, latent_clip].
  bool clip_x0 = true;
  // Stages 2-4 evaluate the network on a batch's slots up to its last real node only
  // (padding there is key-masked, so this is exact up to float rounding); false runs
  // every n_max slot (the reference the tests compare against).
  bool trim_padding = true;
  // A stage whose network batch holds at most this many tokens (scenes x slots) runs on
  // one thread (core/parallel.h SerialRegion): a batch-1 forward is ~45 ops of a few µs,
  // and with the other core busy a descheduled worker stalls every fork/join
  // (docs/inference.md has the measurements). 0 = always use the --threads setting.
  int64_t serial_tokens = 64;
  double latent_clip = 5.0;
  // After S3, scenes without an input graph get their latents projected through the
  // relation VAE: decoded into a graph and encoded again (infer/latent_projection.h).
  bool project_latents = false;
  double guidance_weight = 1.0;  // completion: relation-CE guidance of S3 (Damped rule)
  // > 0: S4's x̂0 guided out of walls and other objects with this weight (infer/layout_guidance.h).
  double layout_guidance = 0.0;
  // Graph requests: after S2, objects joined by a symmetry edge take one size and
  // one set of feature codes (infer/relation_refine.h, symmetry_tie_sources).
  bool symmetry_ties = true;
  // Graph requests: relation refinement of the decoded layout (infer/relation_refine.h);
  // refine.steps = 0 (the default here; `sample graph` turns it on) leaves the
  // model's layout as it is.
  RefineOptions refine = RefineOptions{0};
  // Needed for completion guidance (the given objects' relations) and refinement.
  const relation::RelationExtractor* extractor = nullptr;
  std::ostream* progress = nullptr;  // one line per batch

  // Whether the cascade runs stage id (first <= id <= last), and whether first <= last.
  bool runs(diffusion::StageId id) const {
    return static_cast<int>(id) >= static_cast<int>(first) && static_cast<int>(id) <= static_cast<int>(last);
  }
  bool stage_order_ok() const { return static_cast<int>(first) <= static_cast<int>(last); }
};

struct StageTiming {
  diffusion::StageId stage = diffusion::StageId::Type;
  double seconds = 0;   // wall time over all batches (network, sampler, decoding)
  int runs = 0;         // batches in which the stage ran
  int64_t scenes = 0;   // scenes it ran on
  int64_t slots = 0;    // sum over batches of batch size x slots the network evaluated
};

// Relation refinement over a run (graph requests, refine.steps > 0).
struct RefineSummary {
  double seconds = 0;   // wall time of refine_layout over all scenes
  int64_t scenes = 0;   // scenes refined (graph requests)
  int64_t applied = 0;  // scenes whose refined layout was kept
  int64_t edges = 0, satisfied_before = 0, satisfied_after = 0;
  int64_t sweeps = 0;
};

struct PipelineResult {
  std::vector<data::Room> rooms;    // one per request, uid = request uid
  std::vector<StageTiming> timings;  // stages that ran, in order
  RefineSummary refine;              // after the stages; included in `seconds`
  int64_t symmetry_ties = 0;         // objects that took another's size and codes after S2
  double seconds = 0;                // whole run (stages, decoding, refinement)
  double guidance_loss_first = 0, guidance_loss_last = 0;  // completion diagnostics (last batch)
};

// Throws InputError when a request does not fit the models (more objects than free
// slots, unknown classes, a graph that names missing elements) or a stage needed is
// missing from the model set.
PipelineResult run_pipeline(const ModelSet& models, const std::vector<SceneRequest>& requests,
                            const PipelineOptions& opt);

}  // namespace caslayout::infer
