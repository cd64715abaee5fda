#pragma once
// Per-room-type data configuration (configs/data/<room_type>.json): the mask
// camera, slot limits, the unmapped-object policy, the ATISS filter and the
// augmentation probabilities. Paths inside a config are relative to it; the
// built-in configs are compiled in (data/embedded_configs.h).
#include <set>
#include <string>
#include <vector>

#include "data/vocab.h"

namespace caslayout::data {

enum class UnmappedPolicy { DropObject, RejectRoom };

// ATISS filter_function (docs/design/data.md §5.2).
struct AtissFilterConfig {
  std::string room_type_contains;          // "bed", "living", "dining"
  int min_boxes = 3, max_boxes = 13;
  double max_floor_extent = 6.0;           // metres, on both ground axes
  std::vector<std::string> require_any_of; // bedrooms: a bed class
  double min_box_bottom = -0.005, max_box_top = 4.0;
  double min_scale = 1e-5, max_scale = 5.0;
  std::set<std::string> invalid_rooms;     // room instance ids
  std::set<std::string> black_list;        // 3D-FUTURE jids
};

// docs/design/cascade.md §8 augmentations; the probabilities are per scene.
struct AugmentConfig {
  bool rotate_90 = true;
  bool permute_slots = true;
  double p_mask_elements = 0.3;
  double p_no_floor_plan = 0.2;
  double p_completion = 0.3;
};

struct DataConfig {
  std::string source;        // file (or "configs/data/<type>.json (built in)")
  std::string room_type;
  Vocab vocab;
  double mask_extent = 3.1;  // half-width of the mask window, metres (docs/design/data.md §2.3)
  int mask_size = 64;        // model resolution
  int render_size = 256;     // ATISS room_mask.png resolution
  int max_furniture = 12;
  int max_elements = 0;      // m_max; 0 = derive from training data at the percentile below
  double max_elements_percentile = 99.5;
  double default_ceiling = 2.8;
  double wall_merge_turn_deg = 1.0;
  UnmappedPolicy unmapped = UnmappedPolicy::DropObject;
  AtissFilterConfig filter;
  AugmentConfig augment;
};

DataConfig load_data_config(const std::string& path);
const DataConfig& builtin_data_config(const std::string& room_type);

}  // namespace caslayout::data
