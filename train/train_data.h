#pragma once
// TrainData: the rooms of one run and the batches the trainer feeds its task.
// Loads the train and val splits once (data::load_rooms), fits the normaliser
// on train + val (docs/design/data.md §8), reduces rooms with more building elements than
// m_max (counted, never silent), drops rooms with more furniture than the
// model's slots (counted), and — when a relation task asks — extracts each
// room's relation graph once.
//
// Batches: data::make_batch lays a room out as elements, furniture, padding with
// the docs/design/cascade.md §8 augmentations; the slot permutation is applied here instead
// (make_batch runs with permute_slots off), so the trainer knows which slot
// holds which object and element and can hand the relation VAE the slots of
// every graph node (co-training, docs/design/cascade.md §5).
//
// Ensures: train_batch(step) depends only on (seed, step): the data order is the
//   epoch permutation of (seed, epoch), the augmentation draws come from
//   (seed, step). A resumed run therefore sees exactly the batches it would have.
#include <cstdint>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "data/batch.h"
#include "data/layout.h"
#include "relation/extract.h"
#include "relation/relations.h"
#include "train/train_config.h"

namespace caslayout::train {

struct TrainBatch {
  data::NodeBatch nodes;            // (B, N, ...) in the stage networks' slot layout
  std::vector<data::Room> rooms;    // per room: as batched (elements reduced, rotated by nodes.rotation_k)
  // With graphs: per room its relation graph and the slot of each graph node
  // (furniture k -> the slot of rooms[b].objects[k]; elements likewise; nodes
  // the batch has no slot for, e.g. walls taken from a polygon, get a free padding slot).
  std::vector<const relation::RelationGraph*> graphs;
  std::vector<std::vector<int>> graph_slots;
  // With TrainData::set_noisy_graph_copies on (train batches only): per room a copy
  // of graphs[b] with its values edited at random, same nodes and slots (the
  // VAE-only term of co-training); empty otherwise.
  std::vector<const relation::RelationGraph*> noisy_graphs;
  // Graphs made for this batch only (rooms with furniture dropped, edited copies);
  // `graphs` and `noisy_graphs` point into them (shared_ptr: stable when the batch is moved).
  std::vector<std::shared_ptr<const relation::RelationGraph>> owned_graphs;
  std::vector<size_t> room_ids;     // indices into the split's rooms
  uint64_t seed = 0;                // the augmentation seed the batch was drawn with
  int size() const { return nodes.B; }
};

enum class Split { Train, Val };

struct TrainDataOptions {
  bool graphs = false;      // extract relation graphs (VAE, co-training, S3 latents)
  bool quiet = false;       // no summary on the log stream
  std::string split_train;  // "" = the config's splits
  std::string split_val;
  // Scale with these bounds instead of fitting them on train + val (probing a
  // trained checkpoint on other rooms: its header's normaliser). Not owned.
  const data::Normalizer* normalizer = nullptr;
};

// Position of each node of g in make_batch's unpermuted slot layout of `room` (elements 0..m-1 in
// room.elements order, furniture m..m+n-1, then padding). The extractor numbers element nodes per
// kind (wall_k, door_k, window_k), so node.source counts that kind in room.elements; walls taken
// from the floor polygon (a room listing no wall) get the first padding positions. InputError
// (naming the room) when the graph needs more than N positions.
std::vector<int> graph_node_positions(const data::Room& room, const relation::RelationGraph& g, int N);

class TrainData {
 public:
  // n_max: the model's slot count (m_max = n_max − max_furniture). log: summary lines
  // (rooms, reductions, drops), or nullptr.
  TrainData(const TrainConfig& cfg, int64_t n_max, const TrainDataOptions& opt, std::ostream* log);

  const data::DataConfig& data_config() const { return *data_cfg_; }
  const data::Vocab& vocab() const { return data_cfg_->vocab; }
  const data::Normalizer& normalizer() const { return norm_; }
  const data::BatchSpec& spec() const { return spec_; }
  bool has_graphs() const { return extractor_ != nullptr; }
  const relation::RelationConfig* relation_config() const { return extractor_ ? &extractor_->config() : nullptr; }

  size_t num_rooms(Split s) const { return rooms_[idx(s)].size(); }
  const std::vector<data::Room>& rooms(Split s) const { return rooms_[idx(s)]; }
  // The sparse graph of each room of rooms(s), in the same order (empty without graphs).
  const std::vector<relation::RelationGraph>& graphs(Split s) const { return graphs_[idx(s)]; }
  // Full batches per epoch (the last partial batch is dropped unless the split
  // is smaller than one batch).
  int64_t batches_per_epoch(int batch_size) const;

  // The training batch of `step` (see Ensures).
  TrainBatch train_batch(int64_t step, int batch_size) const;
  // Validation batch `index` (0 .. num_val_batches − 1), identical at every call.
  TrainBatch val_batch(int index, int batch_size) const;
  int num_val_batches(int batch_size, int max_batches) const;
  // Mirroring (cfg.p_mirror) applies to train batches while this is on (the
  // default); the recipe turns it on for the stages that read relation graphs
  // only, so type and property train exactly as without it.
  void set_mirror(bool on) { mirror_on_ = on; }
  bool mirror() const { return mirror_on_ && !mirrored_.empty(); }
  // Furniture drop (cfg.p_drop_furniture) and relation-value noise
  // (cfg.p_relation_noise, relation/graph_noise.h) apply to train batches while
  // this is on (default off); the recipe turns it on for the vae stage only: the
  // box and relation-latent stages would learn partial rooms, and an edited graph
  // no longer describes the room's boxes.
  void set_vae_augmentations(bool on) { vae_aug_on_ = on; }
  bool drop_furniture() const { return vae_aug_on_ && cfg_.augment && cfg_.p_drop_furniture > 0 && extractor_; }
  bool relation_noise() const { return vae_aug_on_ && cfg_.augment && cfg_.p_relation_noise > 0 && extractor_; }
  // Edited copies of the real graphs beside them (TrainBatch::noisy_graphs), with
  // cfg.p_relation_noise / relation_noise_rate, while this is on (default off; the
  // recipe turns it on for co-training with losses.cotrain_noisy_vae_weight > 0).
  // The rooms, their real graphs and every other draw stay as they are.
  void set_noisy_graph_copies(bool on) { noisy_copies_on_ = on; }
  bool noisy_graph_copies() const {
    return noisy_copies_on_ && cfg_.augment && cfg_.p_relation_noise > 0 && extractor_;
  }
  // A batch of the given rooms of a split, augmentation (if enabled) drawn from `seed`.
  TrainBatch make(Split s, const std::vector<size_t>& ids, uint64_t seed) const;

 private:
  static size_t idx(Split s) { return s == Split::Train ? 0 : 1; }
  const TrainConfig& cfg_;
  std::unique_ptr<data::DataConfig> owned_cfg_;
  const data::DataConfig* data_cfg_ = nullptr;
  data::Normalizer norm_;
  data::BatchSpec spec_;
  bool permute_ = false;
  std::vector<data::Room> rooms_[2];
  std::vector<relation::RelationGraph> graphs_[2];
  // With cfg.p_mirror > 0: every train room mirrored (X -> -X) and, with graphs,
  // the graph extracted from the mirrored room (left/right swap, walls renumbered).
  std::vector<data::Room> mirrored_;
  std::vector<relation::RelationGraph> mirrored_graphs_;
  bool mirror_on_ = true;
  bool vae_aug_on_ = false;
  bool noisy_copies_on_ = false;
  std::unique_ptr<relation::RelationExtractor> extractor_;
};

}  // namespace caslayout::train
