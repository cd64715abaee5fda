#pragma once
// The relation-VAE side of training (docs/design/cascade.md §5):
//  - RelationVaeTask: the bidirectional VAE alone (relation CE + KL·kl_weight),
//    on the batch's relation graphs in the stage networks' slot ids;
//  - CoTrainTask: the VAE and the box stage in one loss,
//      total = w_vae·(loss_rel_ce + kl·loss_kl) + w_box·(loss_eps + loss_recon),
//    1 : 1 in the paper; the box stage reads the VAE's latents (samples while
//    training, the posterior mean for validation) moved to its slots, so the
//    diffusion loss backpropagates through the latents into the encoder;
//    optionally plus w_noisy·(VAE loss of randomly edited copies of the graphs),
//    a VAE-only term the box stage never sees;
//  - EncoderLatents: the frozen (co-trained) encoder's posterior means per slot,
//    standardised per channel by their training-set mean and std — the
//    relation_latent stage's targets.
#include <array>
#include <memory>
#include <string>

#include "relation/vae_batch.h"
#include "relation/vae_config.h"
#include "relation/vae_loss.h"
#include "relation/vae_model.h"
#include "train/stage_task.h"
#include "train/task.h"
#include "train/train_config.h"

namespace caslayout::train {

// The run's VAE config: the training config's "vae" block with vocab_size and
// n_max taken from the model config (InputError naming the config on conflicts).
relation::VaeConfig resolve_vae_config(const TrainConfig& cfg);

class RelationVaeTask : public TrainTask {
 public:
  RelationVaeTask(const relation::VaeConfig& cfg, const data::Vocab& vocab, const data::Bounds& element_bounds,
                  Rng& rng);

  std::string name() const override { return "vae"; }
  std::vector<nn::NamedParam> parameters() const override { return vae_->named_parameters("vae"); }
  LossTerms loss(const TrainBatch& batch, const TaskRandom& r) override;
  void set_training(bool on) override;
  void save_model(CheckpointWriter& w, const std::string& prefix) const override;
  void load_model(const CheckpointReader& r, const std::string& prefix) override;
  nlohmann::json header() const override;
  bool needs_graphs() const override { return true; }

  bool training() const { return training_; }
  // The batch's graphs as VAE tensors, node slot ids = the stage networks' slots;
  // noisy: its edited copies (TrainBatch::noisy_graphs) instead.
  relation::VaeBatch vae_batch(const TrainBatch& batch, bool noisy = false) const;
  // Encode, sample (in training mode; the mean otherwise), decode, loss.
  relation::VaeLossTerms vae_loss(const relation::VaeBatch& vb, Rng& rng) const;
  relation::RelationVae& vae() { return *vae_; }
  const relation::VaeConfig& config() const { return cfg_; }

 private:
  relation::VaeConfig cfg_;
  const data::Vocab& vocab_;
  relation::VaeBatchSpec spec_;
  std::unique_ptr<relation::RelationVae> vae_;
  bool training_ = true;
};

class CoTrainTask : public TrainTask {
 public:
  // box: a StageTask whose spec reads relation latents as a given field. Neither is owned.
  // noisy_vae_weight > 0 adds w·(VAE loss of the batch's edited graph copies) while
  // training (TrainConfig::cotrain_noisy_vae_weight); the batches must carry them.
  CoTrainTask(RelationVaeTask& vae, StageTask& box, double vae_weight, double box_weight, CotrainLatent latent,
              double noisy_vae_weight = 0.0);

  std::string name() const override { return "cotrain"; }
  std::vector<nn::NamedParam> parameters() const override;
  LossTerms loss(const TrainBatch& batch, const TaskRandom& r) override;
  void set_training(bool on) override;
  void save_model(CheckpointWriter& w, const std::string& prefix) const override;
  void load_model(const CheckpointReader& r, const std::string& prefix) override;
  nlohmann::json header() const override;
  bool needs_graphs() const override { return true; }
  void begin_step(int64_t step) override { box_.begin_step(step); }

 private:
  RelationVaeTask& vae_;
  StageTask& box_;
  double w_vae_, w_box_;
  CotrainLatent latent_;
  double w_noisy_;
};

// Posterior means of a frozen encoder in slot order, standardised per channel.
class EncoderLatents : public LatentSource {
 public:
  // vae: holds the weights to use (EMA of the co-training); not owned.
  // standardise: false gives the raw means (the box stage trained without co-training).
  EncoderLatents(RelationVaeTask& vae, std::string source_checkpoint, bool standardise);
  // Per-channel mean and std of the posterior means of every node of the training
  // rooms (drawn as in training, `seed` for the augmentation draws).
  void fit(const TrainData& data, int batch_size, uint64_t seed);
  Tensor latents(const TrainBatch& batch) override;
  nlohmann::json header() const override;
  const std::vector<double>& mean() const { return mean_; }
  const std::vector<double>& stddev() const { return std_; }

 private:
  // μ per slot (B, N, L) and the (B, N) occupancy of the batch.
  Tensor raw(const TrainBatch& batch, Tensor* occupied);
  RelationVaeTask& vae_;
  std::string source_;
  bool standardise_;
  std::vector<double> mean_, std_;
  int64_t fitted_nodes_ = 0;
};

}  // namespace caslayout::train
