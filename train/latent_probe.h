#pragma once
// Does the box stage read its relation latents? (issue #8 diagnosis)
//
// For a co-trained checkpoint (OUT/cotrain/model.ckpt) and the rooms of one
// split, this measures the box stage's x0 error at fixed diffusion timesteps with
// the same noise under several latent inputs:
//   mean     the VAE posterior means of the room's true graph, in the slots the
//            nodes occupy (what graph-conditioned generation gives the box stage);
//   sample   posterior samples mu + sigma·eps (what co-training fed it);
//   zero     all-zero latents;
//   shuffled the posterior means moved one node along within each room (node k
//            gets node k+1's latent), so every slot sees some other node's latent.
// A box stage that uses its latents must do clearly better with `mean` than with
// `zero` or `shuffled`; equal errors mean the latents are ignored. The report
// also gives the posterior sigma the box stage saw in training against the
// spread of the means, and checks that every graph node's latent lands in the
// slot that holds that node (type one-hot of the slot = the node's type).
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/checkpoint_io.h"
#include "data/normalize.h"

#include "train/train_config.h"
#include "train/train_data.h"
#include "train/stage_task.h"
#include "train/vae_task.h"

namespace caslayout::train {

struct LatentProbeOptions {
  std::string split = "test";         // rooms to probe (the checkpoint's normaliser scales them)
  std::vector<int> timesteps = {50, 200, 500, 800};
  int batch_size = 32;
  int max_rooms = 0;                  // 0 = every room of the split
  bool augment = false;               // true: rotations and slot permutation as in training
  uint64_t seed = 1;                  // noise draws (the same for every latent mode)
  bool mean_only = false;             // only the "mean" mode (sampled validation)
};

struct LatentProbeRow {
  int t = 0;
  // Mean over furniture slots of the translation x0 error ‖x̂0 − x0‖ (normalised
  // [−1, 1] units, 3-d) and of the rotation (cos, sin) error, per mode.
  std::vector<double> translation, rotation;  // indexed like LatentProbeReport::modes
};

struct LatentProbeReport {
  std::vector<std::string> modes;  // "mean", "sample", "zero", "shuffled"
  std::vector<LatentProbeRow> rows;
  int64_t rooms = 0, furniture_slots = 0;
  double mean_sigma = 0;     // posterior sigma averaged over nodes and channels
  double mu_spread = 0;      // std of the means across nodes, averaged over channels
  double mu_rms = 0;         // rms of the means
  int64_t misplaced_nodes = 0;  // graph furniture nodes whose latent slot holds another type
  nlohmann::json to_json() const;
};

// The normaliser a trainer checkpoint was trained with (meta/data/normalizer);
// InputError naming the file when the block is missing.
data::Normalizer checkpoint_normalizer(const CheckpointReader& r);

// cfg: the training config of the run (model sizes, VAE, relations, data path);
// checkpoint: its cotrain model.ckpt (the header's normaliser is used).
LatentProbeReport probe_latent_use(const TrainConfig& cfg, const std::string& checkpoint,
                                   const LatentProbeOptions& opt);

// The probe on networks already built and loaded (evaluation mode): the rooms are
// the first opt.max_rooms (0 = all) of data's train split, which the caller fills
// with the rooms to probe (TrainDataOptions::split_train), without augmentation
// unless it wants it.
LatentProbeReport probe_latents(RelationVaeTask& vae, StageTask& box, const TrainConfig& cfg, const TrainData& data,
                                const LatentProbeOptions& opt);

// The data set the probe reads: the rooms of `split`, scaled with `norm`, with
// their sparse graphs, augmentation as opt.augment.
std::unique_ptr<TrainData> probe_data(const TrainConfig& cfg, const std::string& split, bool augment,
                                      const data::Normalizer& norm, TrainConfig* probe_cfg);

}  // namespace caslayout::train
