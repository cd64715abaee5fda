#pragma once
// Reconstruction accuracy of a relation VAE over a set of rooms (the issue's
// acceptance figure: edge-subcategory accuracy per category on a test split),
// and the standalone VAE checkpoint used by `caslayout vae fit / eval`.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "data/normalize.h"
#include "relation/vae_batch.h"
#include "relation/vae_loss.h"
#include "relation/vae_model.h"

namespace caslayout::relation {

struct VaeEvalOptions {
  int batch_size = 64;
  // Slot ids as in training (random draws from [0, n_max), seeded) or the positions.
  bool random_slots = true;
  uint64_t seed = 1;
};

// One mispredicted pair: room index (into the evaluated rooms), graph nodes
// subj -> ref, category, target and predicted values (0 = None).
struct VaePairError {
  size_t room = 0;
  int subj = -1, ref = -1;
  Category cat = Category::Direction;
  int target = 0, predicted = 0;
};

// Encodes every room, decodes the posterior mean and counts (no gradients).
// errors, if given, receives up to max_errors mispredicted pairs in room order.
VaeAccuracy evaluate_vae(const RelationVae& vae, const std::vector<VaeRoom>& rooms, const VaeBatchSpec& spec,
                         const VaeEvalOptions& opt = {}, std::vector<VaePairError>* errors = nullptr,
                         size_t max_errors = 0);

// Per category: pair accuracy, edge accuracy, counts; plus the pooled figures.
nlohmann::json accuracy_to_json(const VaeAccuracy& acc);

// A VAE alone in one file: nn::save_module state plus meta["config"] =
// {"vae": VaeConfig, "room_type", "normalizer", "max_furniture", "m_max", "info"}.
struct VaeCheckpoint {
  VaeConfig config;
  std::string room_type;
  data::Normalizer normalizer;  // element bounds scale the OBB conditions
  int max_furniture = 0, m_max = 0;
  nlohmann::json info = nlohmann::json::object();  // training summary (steps, losses, data)
};
void save_vae_checkpoint(const std::string& path, const RelationVae& vae, const VaeCheckpoint& meta);
// Reads the meta, builds the network and loads its weights. Throws InputError
// naming the file for a missing or malformed meta block or mismatched tensors.
std::unique_ptr<RelationVae> load_vae_checkpoint(const std::string& path, VaeCheckpoint* meta);

}  // namespace caslayout::relation
