#pragma once
// StageTask: any of the four CasLayout stages as a TrainTask, built from its
// StageSpec (nothing here asks which stage it is). Loss (docs/design/cascade.md §4):
//   loss_eps   = Σ over weighted coordinates of (ε̂ − ε)², divided by the number
//                of valid slots (summed over a slot's channels, not averaged);
//   loss_recon = (1/m) Σ_i ‖B̂_i − B_i‖² over the m building-element slots (L_rc);
//   total      = loss_eps + recon_weight · loss_recon;
// the size channels' terms of loss_eps count size_weight times (1 = docs/design/cascade.md);
// with floor_weight / overlap_weight / wall_weight > 0 the box stage adds the geometric
// terms of train/layout_penalty.h on its x̂0, weighted by ᾱ_t^geometry_alpha_power
// (loss_floor, loss_overlap, loss_wall).
// Stages that read relation latents take them from a LatentSource (the frozen,
// co-trained encoder) or, while co-training, from loss_with()'s argument.
#include <array>
#include <memory>
#include <optional>
#include <string>

#include "data/normalize.h"
#include "diffusion/denoiser.h"
#include "diffusion/denoiser_config.h"
#include "diffusion/schedule.h"
#include "diffusion/stage_spec.h"
#include "train/stage_inputs.h"
#include "train/task.h"
#include "train/train_config.h"

namespace caslayout::train {

// Relation latents (B, N, 32) in slot order for a batch (no gradient).
class LatentSource {
 public:
  virtual ~LatentSource() = default;
  virtual Tensor latents(const TrainBatch& batch) = 0;
  // Header entries describing the latents (e.g. their standardisation).
  virtual nlohmann::json header() const = 0;
};

struct StageTaskOptions {
  diffusion::ScheduleConfig schedule;
  diffusion::ObjectiveConfig objective;
  diffusion::TimeInput time_input = diffusion::TimeInput::Index;
  double recon_weight = 1.0;
  double size_weight = 1.0;
  double floor_weight = 0.0, overlap_weight = 0.0, wall_weight = 0.0;
  double geometry_alpha_power = 1.0;
  // Weights that hold before a step (StageRun::geometry_phases); the weights above
  // hold after the last phase.
  std::vector<GeometryPhase> geometry_phases;
  // The normaliser's furniture bounds (x̂0 back to metres); required by the geometric terms.
  std::optional<data::Bounds> furniture;
};
// The options of stage `task` (type, property, relation_latent, box or cotrain).
StageTaskOptions stage_task_options(const TrainConfig& cfg, const std::string& task);

class StageTask : public TrainTask {
 public:
  // The network is initialised from rng.
  StageTask(const diffusion::StageSpec& spec, const diffusion::ModelConfig& model, const StageTaskOptions& opt,
            Rng& rng);

  std::string name() const override { return spec_.name; }
  std::vector<nn::NamedParam> parameters() const override { return net_->named_parameters("denoiser"); }
  LossTerms loss(const TrainBatch& batch, const TaskRandom& r) override;
  // rel_latent: (B, N, 32) in slot order (may carry a graph), or undefined to
  // use the LatentSource.
  LossTerms loss_with(const TrainBatch& batch, const TaskRandom& r, const Var& rel_latent);
  void set_training(bool on) override { net_->train(on); }
  void save_model(CheckpointWriter& w, const std::string& prefix) const override;
  void load_model(const CheckpointReader& r, const std::string& prefix) override;
  nlohmann::json header() const override;
  bool needs_graphs() const override { return latent_source_ != nullptr; }
  void begin_step(int64_t step) override { step_ = step; }

  bool reads_latents() const { return spec_.encoded.has(diffusion::Field::RelLatent); }
  // Not owned; must outlive the task.
  void set_latent_source(LatentSource* s) { latent_source_ = s; }
  const diffusion::StageSpec& spec() const { return spec_; }
  diffusion::StageDenoiser& denoiser() { return *net_; }
  const diffusion::Schedule& schedule() const { return schedule_; }
  const StageTaskOptions& options() const { return opt_; }

 private:
  bool uses_layout_terms() const;
  // The phase the current step is in; null past the last (the losses' and diffusion's values hold).
  const GeometryPhase* current_phase() const;
  // floor, overlap and wall weights at the current step.
  std::array<double, 3> geometry_weights() const;
  // The objective at the current step: the phase's t_power, if it has one.
  diffusion::ObjectiveConfig current_objective() const;
  // loss_floor, loss_overlap and loss_wall of the box stage's x̂0, added into lt's total (weighted) and terms.
  void add_layout_terms(const TrainBatch& batch, const StageTargets& st, const Var& out, LossTerms* lt) const;

  diffusion::StageSpec spec_;
  diffusion::ModelConfig model_;
  StageTaskOptions opt_;
  diffusion::Schedule schedule_;
  std::unique_ptr<diffusion::StageDenoiser> net_;
  LatentSource* latent_source_ = nullptr;
  int64_t step_ = 0;  // the trainer's step (begin_step), for geometry_phases
};

// The model config in the configs/models schema (what the checkpoint header stores).
nlohmann::json model_config_to_json(const diffusion::ModelConfig& m);

}  // namespace caslayout::train
