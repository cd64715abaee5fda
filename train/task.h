#pragma once
// TrainTask: what the one Trainer loop (train/trainer.h) trains (STYLE B6). A
// task owns its networks and turns a batch into named loss terms; the trainer
// owns everything else (parameter buffer, AdamW, clipping, schedule, EMA,
// logging, validation, checkpoints, resume, the NaN guard), so every stage,
// the relation VAE and the co-training run through identical machinery.
//
// Implementations: StageTask (any of the four stages, from its StageSpec),
// RelationVaeTask, CoTrainTask (VAE + box stage, one loss, 1 : 1).
//
// Requires: parameters() lists every trainable parameter exactly once under a
//   stable dotted name and never changes over the task's life (the trainer
//   binds them into one flat buffer); loss() draws randomness only from the
//   TaskRandom it is given (so a step is a pure function of params, batch and
//   seeds) and builds its graph with grad enabled for training.
// Ensures: loss().total is a one-element Var whose backward reaches the
//   parameters; every entry of terms is a one-element Var logged under its name.
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/checkpoint_io.h"
#include "core/rng.h"
#include "core/var.h"
#include "diffusion/sampler_random.h"
#include "nn/module.h"
#include "train/train_data.h"

namespace caslayout::train {

struct LossTerms {
  Var total;                                            // backward() runs on this
  std::vector<std::pair<std::string, Var>> terms;       // "loss_eps", "loss_recon", ...
  std::vector<std::pair<std::string, double>> metrics;  // logged, not differentiated
  // For data-parallel training (train/distributed.h), optional: per term the
  // count its value is normalised by and its coefficient in total (total =
  // Σ coef_k · term_k), so ranks weight their shares by count; without them
  // ranks are weighted by their rows. metric_additive[m]: metric m is a count
  // (summed over ranks), else a mean (weighted by rows).
  std::vector<double> term_counts, term_coefs;
  std::vector<bool> metric_additive;
};

// The generators of one step (train/seeds.h derives them from the run seed and step).
struct TaskRandom {
  diffusion::RandomSource& noise;  // diffusion t and ε
  Rng& rng;                        // dropout masks, VAE posterior samples
};

class TrainTask {
 public:
  virtual ~TrainTask() = default;
  virtual std::string name() const = 0;
  virtual std::vector<nn::NamedParam> parameters() const = 0;
  virtual LossTerms loss(const TrainBatch& batch, const TaskRandom& r) = 0;
  // Training (dropout on) or evaluation mode of every network of the task.
  virtual void set_training(bool on) = 0;
  // Every network tensor of the task (frozen ones included) as "<prefix>.<path>";
  // load validates the whole set first (one InputError listing all problems).
  virtual void save_model(CheckpointWriter& w, const std::string& prefix) const = 0;
  virtual void load_model(const CheckpointReader& r, const std::string& prefix) = 0;
  // What inference needs to rebuild the networks from a checkpoint alone (sizes,
  // stage, conventions, latent standardisation ...); merged into the header.
  virtual nlohmann::json header() const = 0;
  // True when batches must carry relation graphs (TrainDataOptions::graphs).
  virtual bool needs_graphs() const { return false; }
  // The trainer's step before each update's loss() (and before validation): for
  // loss weights that change over a stage (StageRun::geometry_phases).
  virtual void begin_step(int64_t /*step*/) {}
};

}  // namespace caslayout::train
