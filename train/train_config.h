#pragma once
// TrainConfig: one training run's settings (configs/train/<room>_<size>.json),
// parsed once at the edge into typed values (STYLE B9/B12): which model and
// relation-VAE sizes, where the rooms are, the optimiser, EMA, noise schedule,
// loss weights, per-stage step counts and the logging / checkpoint cadence.
// Paths inside a config are relative to the config file. Unknown keys are
// InputErrors with a "did you mean".
//
// File shape (every key but "room_type" and "model" optional; defaults follow
// docs/design/cascade.md §7):
//   {"format": "caslayout-train", "version": 1, "room_type": "bedroom",
//    "model": "../models/bedroom_cpu128.json", "vae": {VaeConfig keys},
//    "relations": "../relations/bedroom.json",
//    "data": {"path", "config", "featcodes", "train_split", "val_split", "filter", "augment", "augmentations": {...}},
//    "seed", "batch_size", "val_batch_size",
//    "optimizer": {"lr", "beta1", "beta2", "eps", "weight_decay", "grad_clip", "decay"},
//    "lr_schedule": {"shape", "warmup_steps", "min_lr", "decay_per_epoch"},
//    "ema": {"max_decay", "power"},
//    "diffusion": {"beta_schedule", "num_train_steps", "beta_start", "beta_end", "prediction", "time_input", "t_min"},
//    "losses": {"recon_weight", "size_weight", "cotrain_vae_weight", "cotrain_box_weight", "cotrain_latent",
//               "cotrain_noisy_vae_weight", "floor_weight", "overlap_weight",
//               "geometry_alpha_power"},
//    "stages": {"<stage>": {"steps", "batch_size"[, "init_vae" (cotrain)]}, ...},
//    "logging": {"val_every", "val_batches", "checkpoint_every", "keep_checkpoints", "progress_every",
//                "sample_metrics", "sample_every", "sample_rooms", "sample_steps", "sample_sampler",
//                "sample_seed", "keep_best"}}
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "data/data_config.h"
#include "diffusion/denoiser_config.h"
#include "diffusion/objective.h"
#include "diffusion/schedule.h"
#include "nn/adamw.h"
#include "nn/ema.h"
#include "nn/lr_schedule.h"

namespace caslayout::train {

// The trainable units `caslayout train --stage` accepts. "cotrain" is the relation
// VAE and the box stage trained jointly (docs/design/cascade.md §5); "vae" and "box" alone are
// the no-co-training ablation.
const std::vector<std::string>& known_task_names();
// `--stage all`: type, property, cotrain, relation_latent (S3 needs the co-trained encoder).
const std::vector<std::string>& recipe_task_names();

// Which latent the box stage reads while co-training (docs/design/cascade.md §5, open point 12).
enum class CotrainLatent { Sample, Mean };

struct GeometryPhase {
  int64_t until_step = 0;
  double floor_weight = 0.0, overlap_weight = 0.0, wall_weight = 0.0;
  // The training-index law's power within the phase (diffusion.t_power); unset = the run's.
  // The kept bedroom line drew t uniformly up to step 3000, then with p = 2 (docs/training.md).
  std::optional<double> t_power;
};

struct StageRun {
  int64_t steps = 0;
  int batch_size = 0;  // 0 = the config's batch_size
  // cotrain only: "vae" = start the co-trained VAE from the vae stage's EMA
  // weights (OUT/vae/model.ckpt), the box stage from scratch; `all` then runs vae
  // before cotrain. "" = both from scratch. The VAE alone runs ~8x faster per
  // step than co-training, so most of its steps are cheap there.
  std::string init_vae;
  // Warm restarts of the cosine schedule (nn::LrSchedule::restarts; JSON
  // cosine_restart_at, one step or an increasing list; empty = none): up to R1 the
  // run follows an R1-step run's schedule, then an R2-step run's, ..., then that of
  // a `steps`-step run, as a run finished and resumed with more steps each time
  // (the living-room vae stage of the session-8 set: 8000, 12000, then 20000).
  std::vector<int64_t> cosine_restarts;
  // What this stage's network predicts, when it differs from diffusion.prediction
  // (JSON "prediction": epsilon, x0 or v). v-prediction weights high-noise x̂0 errors
  // at (SNR + 1) instead of SNR, which makes the box stage read its relation latents
  // where the layout's gist is decided (docs/training.md, "v-prediction ...").
  std::optional<diffusion::PredictionType> prediction;
  // The training-index law's power for this stage, when it differs from diffusion.t_power
  // (JSON "t_power", [1, 100]): the bedroom box stage trains with p = 2, its type and
  // property stages with the uniform draw (docs/training.md, "Session 14").
  std::optional<double> t_power;
  // Box-stage geometric weights that hold before a step (JSON geometry_phases:
  // [{"until_step": N, "floor_weight": w, "overlap_weight": w, "wall_weight": w, "t_power": p},
  // ...], until_step increasing, weights default 0, t_power optional); from the last phase's
  // until_step on, the losses' weights and the stage's t_power hold. The shipped bedroom set's cotrain ran floor 3 and
  // overlap 1 up to step 12000, then floor 1 and no overlap (docs/training.md).
  std::vector<GeometryPhase> geometry_phases;
};

struct TrainConfig {
  std::string source;     // the config file
  std::string room_type;  // canonical
  std::string model_path;
  diffusion::ModelConfig model;
  nlohmann::json vae;     // VaeConfig keys (vocab_size and n_max filled in from the model)
  std::string relations_path;  // "" = configs/relations/<room_type>.json next to the model configs

  // Data
  std::string data_path;
  std::string data_config_path;  // "" = the built-in config of the room type
  std::string featcodes_path;    // feature-code table (data/featcodes.h); "" = none, S2 learns sizes only
  std::string train_split = "train", val_split = "val";
  std::string filter;            // "" or "atiss"
  bool augment = true;           // docs/design/cascade.md §8 (the G variant); false = CasLayout without augmentation
  data::AugmentConfig augmentations;  // from the data config, then overridden here
  bool augmentations_overridden = false;
  // Probability of training on the room mirrored left/right (X -> -X) with its
  // relation graph extracted again from the mirrored layout: a new graph (left and
  // right swapped, walls renumbered), not a relabelling of the old one. Train
  // batches only; 0 = off (data.augmentations.p_mirror).
  double p_mirror = 0;
  // Probability of training on the room with some furniture removed (each object
  // with probability drop_furniture_rate, at least one kept) and its relation
  // graph extracted again: zones, anchors and nearest walls are recomputed, so it
  // is a new room and graph, not a subgraph. Train batches of the vae stage only
  // (a warm start for cotrain: stages.cotrain.init_vae): the box and
  // relation-latent stages would learn partial rooms; 0 = off
  // (data.augmentations.p_drop_furniture / drop_furniture_rate).
  double p_drop_furniture = 0;
  double drop_furniture_rate = 0.25;
  // Probability of training the relation VAE on the room's graph with edge values
  // edited at random (each edge with probability relation_noise_rate; see
  // relation/graph_noise.h). The VAE must then encode the edges it reads rather
  // than recall the training rooms' relation statistics. Train batches of the vae
  // stage only; 0 = off (data.augmentations.p_relation_noise / relation_noise_rate).
  double p_relation_noise = 0;
  double relation_noise_rate = 0.1;

  uint64_t seed = 1;
  int batch_size = 64;
  int val_batch_size = 0;  // 0 = batch_size

  nn::AdamWConfig adamw;
  double grad_clip = 10.0;        // docs/design/cascade.md §7 (DS value)
  bool decay_matrices_only = false;
  nn::LrSchedule lr;
  nn::EmaConfig ema;

  diffusion::ScheduleConfig schedule;
  diffusion::ObjectiveConfig objective;
  diffusion::TimeInput time_input = diffusion::TimeInput::Index;

  double recon_weight = 1.0;  // L = L_eps + w·L_rc (docs/design/cascade.md §4: weight 1 [PROP])
  // Weight of the 3 size channels in S2's ε loss (docs/design/cascade.md §4 sums all 259 of
  // size + feature codes with weight 1, so sizes carry about 1 % of the loss;
  // short CPU schedules then leave sizes nearly class-blind). 1 = docs/design/cascade.md.
  double size_weight = 1.0;
  double cotrain_vae_weight = 1.0, cotrain_box_weight = 1.0;  // paper: 1 : 1
  // Weight of a second, VAE-only term in co-training: the relation loss of the same
  // rooms' graphs with their values edited at random (data.augmentations
  // p_relation_noise / relation_noise_rate, relation/graph_noise.h). The box stage
  // keeps reading the latents of the real graphs; this term only stops co-training
  // from undoing what the noise taught the vae stage (docs/relation_vae.md,
  // session 7). 0 = off, the paper's loss.
  double cotrain_noisy_vae_weight = 0.0;
  // The box stage's geometric terms on x̂0 (train/layout_penalty.h); 0 = off (docs/design/cascade.md's loss).
  double floor_weight = 0.0, overlap_weight = 0.0, wall_weight = 0.0;
  double geometry_alpha_power = 1.0;  // each room's geometric terms weighted by ᾱ_t^p
  CotrainLatent cotrain_latent = CotrainLatent::Sample;

  std::map<std::string, StageRun> stages;  // by task name

  int64_t val_every = 500;
  int val_batches = 2;
  int64_t checkpoint_every = 1000;
  int keep_checkpoints = 2;
  int64_t progress_every = 50;  // non-terminal stderr: one progress line per this many steps

  // Sampled validation (train/sample_metrics.h, docs/training.md "Sampled metrics"):
  // every sample_every steps (and at a stage's last step) layouts sampled with the
  // EMA weights on the first sample_rooms val rooms, sample_sampler with
  // sample_steps steps, seed sample_seed, scored and logged as "sample" lines.
  bool sample_metrics = true;
  int64_t sample_every = 250;
  int sample_rooms = 64;
  int sample_steps = 15;
  std::string sample_sampler = "unipc";
  uint64_t sample_seed = 1;
  // S4's layout guidance weight while sampling (0 = off, the networks alone); not a config key:
  // `train score --layout-guidance W` sets it to score guided sampling (infer/layout_guidance.h).
  double sample_layout_guidance = 0.0;
  // logging.keep_best: task -> metric whose best sampled score keeps best.ckpt.
  // A plain string in the config applies to every task that logs that metric.
  std::map<std::string, std::string> keep_best;
  std::string keep_best_for(const std::string& task) const;  // "" = none

  nlohmann::json resolved;  // the whole config with defaults filled in (stored in checkpoints)

  // Steps of a task (InputError naming the config if the task has none).
  const StageRun& stage(const std::string& task) const;
  int batch_size_for(const std::string& task) const;
  // diffusion.prediction with the stage's own "prediction" in its place, if it has one.
  diffusion::ObjectiveConfig objective_for(const std::string& task) const;
};

// Reads and validates a training config; the model config it names is loaded too.
TrainConfig load_train_config(const std::string& path);

// The resolved config as JSON (paths absolute as resolved, defaults filled in).
nlohmann::json train_config_to_json(const TrainConfig& c);
// [{"until_step", "floor_weight", "overlap_weight", "wall_weight"[, "t_power"]}, ...] as the config and the checkpoint header write them.
nlohmann::json geometry_phases_to_json(const std::vector<GeometryPhase>& phases);

}  // namespace caslayout::train
