#pragma once
// Batching rooms into the node-vector layout of docs/design/cascade.md §1-2: every room
// becomes n_max = max_furniture + m_max slots holding its building elements
// (wall, door, window; given, never noised), its furniture, and None padding,
// randomly permuted; plus a binary floor mask. The arrays are plain float
// buffers with explicit dims (row-major), so the train layer can wrap them in
// tensors without copying. Augmentations (docs/design/cascade.md §8) are applied here, each
// drawn from the caller's seeded generator.
#include <array>
#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "data/data_config.h"
#include "data/normalize.h"
#include "data/vocab.h"

namespace caslayout::data {

struct NodeBatch {
  int B = 0;          // rooms
  int N = 0;          // slots per room (n_max)
  int V = 0;          // node types: furniture classes, wall, door, window, None
  int M = 0;          // floor-mask side
  int feat_dim = 0;   // per-slot feature code width (0 when no codes were given)
  std::vector<float> type_onehot;     // [B, N, V]  one-hot 0/1 (callers map to ±1 as needed)
  std::vector<int32_t> type_index;    // [B, N]     argmax of type_onehot
  std::vector<float> size;            // [B, N, 3]  half sizes (a, b, h) scaled to [-1, 1]; 0 for None
  std::vector<float> translation;     // [B, N, 3]  (X, Y, Z) scaled to [-1, 1]; 0 for None
  std::vector<float> rotation;        // [B, N, 2]  (cos θ, sin θ); 0 for None
  std::vector<float> feat;            // [B, N, feat_dim] feature-code one-hots in ±1; 0 when unknown
  std::vector<float> slot_mask;       // [B, N]     1 = element or furniture, 0 = None
  std::vector<float> element_mask;    // [B, N]     1 = building element (kept, not masked to None)
  std::vector<float> furniture_mask;  // [B, N]     1 = furniture
  std::vector<float> known_mask;      // [B, N]     completion: furniture given clean (no loss)
  std::vector<float> floor_mask;      // [B, M, M]  1 = floor (all ones without a floor plan)
  std::vector<float> has_floor_plan;  // [B]        0 when the no-floor-plan variant was drawn
  std::vector<std::vector<std::array<double, 2>>> floor_polygons;  // [B] the floor as drawn (after the
                                      // quarter turn), metres; empty without a floor plan (geometric losses)
  std::vector<int32_t> rotation_k;    // [B]        quarter turns applied
  std::vector<std::string> uids;      // [B]
};

struct BatchSpec {
  const Vocab* vocab = nullptr;
  Normalizer norm;
  int max_furniture = 12;
  int m_max = 0;             // required > 0
  int mask_size = 64;
  int render_size = 256;     // rasterised at this size, then resized to mask_size (ATISS pipeline)
  double mask_extent = 3.1;
  bool augment = false;      // apply cfg augmentations
  AugmentConfig aug;
  // Feature codes per jid (docs/design/cascade.md §6): codes_per_object indices in [0, code_size).
  std::map<std::string, std::vector<int>> feat_codes;
  int codes_per_object = 4, code_size = 64;
  std::string config_source;  // named in limit errors

  int n_max() const { return max_furniture + m_max; }
};

// Fills a BatchSpec from a data config; m_max from the config, or derived from
// `train_rooms` at the config's percentile when the config says 0.
BatchSpec make_batch_spec(const DataConfig& cfg, const Normalizer& norm, const std::vector<Room>& train_rooms);

struct BatchReport {
  int rooms_reduced = 0;      // rooms whose elements were merged down to m_max
  int elements_removed = 0;
};

// Builds one batch. Throws InputError if a room has more furniture than
// max_furniture (the message names the limit); rooms with more than m_max
// elements are reduced (counted in `report`).
NodeBatch make_batch(const std::vector<const Room*>& rooms, const BatchSpec& spec, std::mt19937_64& rng,
                     BatchReport* report = nullptr);

// Seeded epoch order: the room indices shuffled by (seed, epoch), cut into
// batches of batch_size (the last one may be smaller).
std::vector<std::vector<size_t>> epoch_batches(size_t n_rooms, int batch_size, uint64_t seed, uint64_t epoch);

}  // namespace caslayout::data
