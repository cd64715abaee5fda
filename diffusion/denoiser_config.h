#pragma once
// DenoiserConfig: the sizes of one stage network, read from a model config
// (configs/models/<room>_<size>.json). The stage itself (which fields are noised,
// which contexts are attended) comes from its StageSpec, not from here.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "diffusion/stage_spec.h"

namespace caslayout::diffusion {

struct DenoiserConfig {
  int vocab_size = 25;        // V = furniture classes + wall, door, window + None
  int64_t n_max = 32;         // slots; also the fixed period of the slot code (docs/design/cascade.md §2)
  int64_t d_model = 256;
  int heads = 4;
  int blocks = 5;
  int64_t ffn_hidden = 1024;  // GEGLU hidden width (4·d)
  int64_t t_dim = 128;        // timestep embedding width
  double dropout = 0.1;
  // The slot code tells same-class elements apart; tests switch it off to check
  // permutation equivariance.
  bool slot_code = true;
  // Token encoders (docs/design/cascade.md §2)
  int64_t enc_category = 256, enc_box = 128, enc_feat = 64, enc_rel = 64;
  // Floor-plan encoder: resolution × resolution binary mask cut into patch × patch tiles.
  int64_t floor_resolution = 64, floor_patch = 8;
};

// A model config file: shared sizes plus the room type; every stage network of
// the cascade is built from it.
struct ModelConfig {
  std::string source;      // path it was read from
  std::string room_type;   // "bedroom", "livingroom", "diningroom"
  std::string size_name;   // e.g. "cpu256", "paper"
  DenoiserConfig denoiser;
  std::vector<StageId> stages;  // stages to build (default: all four)
};

// Reads and validates a model config (unknown keys, bad values: InputError with
// the file and the JSON pointer).
ModelConfig load_model_config(const std::string& path);
// The same from JSON in memory (a checkpoint header's block); `source` names it in
// errors ("file /json/pointer") and becomes ModelConfig::source.
ModelConfig model_config_from_json(const nlohmann::json& j, const std::string& source);

}  // namespace caslayout::diffusion
