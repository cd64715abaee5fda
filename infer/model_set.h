#pragma once
// A model set: the inference files of one `caslayout train --out DIR` run (or a
// shipped models/<room>/ folder of the same layout), rebuilt from the files alone
// (docs/training.md "Checkpoint header"):
//   DIR/type/model.ckpt             S1
//   DIR/property/model.ckpt         S2
//   DIR/relation_latent/model.ckpt  S3 (+ the latent mean/std S4 reads S3 through)
//   DIR/cotrain/model.ckpt          S4 and the relation VAE, co-trained
//   (ablation: DIR/box/model.ckpt with DIR/vae/model.ckpt instead of cotrain)
// Every file must agree on the vocabulary, the room type, the slot layout and the
// normaliser; a file of the wrong task or stage, a missing file (of a stage asked
// for) or a tensor of the wrong shape is an InputError naming the file.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "data/normalize.h"
#include "data/vocab.h"
#include "diffusion/denoiser.h"
#include "diffusion/sampler_config.h"
#include "diffusion/schedule.h"
#include "diffusion/stage_spec.h"
#include "relation/vae_model.h"

namespace caslayout::infer {

struct StageModel {
  std::string path;  // the checkpoint it came from
  const diffusion::StageSpec* spec = nullptr;
  diffusion::ModelConfig model;
  std::unique_ptr<diffusion::StageDenoiser> net;  // EMA weights, evaluation mode
  std::unique_ptr<diffusion::Schedule> schedule;
  diffusion::TimeInput time_input = diffusion::TimeInput::Index;
  diffusion::PredictionType prediction = diffusion::PredictionType::Epsilon;
  bool feat_trained = false;  // S2: feature codes carried loss (else held at 0, as in training)
};

// S3 output x std + mean is what S4 reads (docs/training.md, the recipe step 4).
struct LatentStats {
  std::vector<double> mean, std;
};

struct LoadModelsOptions {
  // Stages that must be present (missing files are errors); the others are
  // loaded when their file exists.
  std::vector<diffusion::StageId> required;
  bool require_vae = false;
};

class ModelSet {
 public:
  static std::unique_ptr<ModelSet> load(const std::string& dir, const LoadModelsOptions& opt = {});

  const std::string& dir() const { return dir_; }
  const std::string& room_type() const { return vocab_.room_type; }
  const data::Vocab& vocab() const { return vocab_; }
  const data::Normalizer& normalizer() const { return norm_; }
  int n_max() const { return n_max_; }
  int max_furniture() const { return max_furniture_; }
  int m_max() const { return m_max_; }
  int mask_size() const { return mask_size_; }
  int render_size() const { return render_size_; }
  double mask_extent() const { return mask_extent_; }

  bool has(diffusion::StageId id) const { return stages_[static_cast<size_t>(id)] != nullptr; }
  // InputError naming the missing file when absent.
  const StageModel& stage(diffusion::StageId id) const;
  bool has_vae() const { return vae_ != nullptr; }
  relation::RelationVae& vae() const;  // InputError when absent
  const std::string& vae_path() const { return vae_path_; }
  const LatentStats& latent_stats() const { return latent_stats_; }
  // One line per loaded file: stage, path, parameters.
  std::vector<std::string> describe() const;

 private:
  ModelSet() = default;
  void adopt_data_header(const nlohmann::json& meta, const std::string& path);
  // The steps of load(): S1-S3 (one file each), S4 and the VAE (co-trained, or
  // box/ + vae/), the checks of the whole set.
  void load_stage_file(diffusion::StageId id, const std::string& path);
  void read_latent_stats(const nlohmann::json& task_header, const std::string& path);
  void load_box_and_vae(const std::string& dir, bool want_box, bool want_vae);
  void check_stage_model(const StageModel& sm) const;
  void check_set(const std::string& dir) const;
  std::string dir_;
  bool have_data_ = false;
  nlohmann::json data_ref_;  // vocab/slots/normalizer of the first file, compared with the others
  std::string data_ref_path_;
  data::Vocab vocab_;
  data::Normalizer norm_;
  int n_max_ = 0, max_furniture_ = 0, m_max_ = 0;
  int mask_size_ = 64, render_size_ = 256;
  double mask_extent_ = 3.1;
  std::array<std::unique_ptr<StageModel>, diffusion::kNumStages> stages_;
  std::array<std::string, diffusion::kNumStages> expected_paths_;
  std::unique_ptr<relation::RelationVae> vae_;
  std::string vae_path_;
  LatentStats latent_stats_;
};

}  // namespace caslayout::infer
