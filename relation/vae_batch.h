#pragma once
// Relation graphs as dense tensors for the relation VAE (docs/design/cascade.md §5,
// docs/design/relations.md §5).
//
// Room b's graph node k sits at position k of the N axis (furniture first, then
// walls, doors, windows, as RelationGraph orders them); positions past the room's
// node count are padding (node_mask 0). Each position also carries a slot id, the
// index its slot code is computed from: the position itself, a random draw from
// [0, n_max) (training: the slots of the stage networks are randomly permuted,
// docs/design/cascade.md §8) or ids given by the caller (co-training: the slots the room's nodes
// occupy in the stage network's NodeBatch). Slot ids, not positions, are what the
// network sees, so the N axis can stay as short as the batch's largest graph.
//
// Edges are dense (B, N, N): entry (i, j) is the directed pair i -> j (i the
// subject, j the reference). One pair has at most one edge per category; its
// token merges them: [slot code i ; slot code j ; category multi-hot (5) ;
// subcategory multi-hot (16)]. The 16 subcategory entries are disjoint per
// category, so the merged token loses nothing against one token per category.
//
// Targets per category are (B, N, N) subcategory values: 1..K for an edge, 0 (None)
// for a valid pair without one, kIgnoreTarget for pairs the category cannot hold
// (a node with itself, padding, furniture categories between anything but two
// furniture nodes, arch distance from anything but furniture to an element).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/index_tensor.h"
#include "core/rng.h"
#include "core/tensor.h"
#include "data/layout.h"
#include "data/normalize.h"
#include "data/vocab.h"
#include "relation/relations.h"
#include "relation/vae_config.h"

namespace caslayout::relation {

constexpr int32_t kIgnoreTarget = -100;
// Width of a node's OBB condition: (s3, t3, cos, sin), as the stage networks' E_box.
constexpr int kObbDim = 8;

// What encoder and decoder read about the nodes themselves.
struct VaeNodes {
  Tensor type_onehot;  // (B, N, V); padding is the None type
  Tensor slot_code;    // (B, N, P); all zero when the slot code is off
  Tensor obb;          // (B, N, 8); building elements only, 0 for furniture and padding
  Tensor node_mask;    // (B, N) 1 = node, 0 = padding
};

struct VaeBatch {
  int B = 0, N = 0;
  VaeNodes nodes;
  IndexTensor slot;         // (B, N) slot id per position, -1 for padding
  IndexTensor kind;         // (B, N) NodeKind as int, -1 for padding
  Tensor edge_tokens;       // (B, N, N, edge_feat_dim); 0 where no edge
  Tensor edge_mask;         // (B, N, N) 1 = at least one edge i -> j
  std::array<IndexTensor, kNumCategories> targets;  // each (B, N, N)
  std::vector<std::string> uids;
  std::vector<int> num_nodes;  // per room

  // Number of targets of category c that are not ignored / that are edges (not None).
  int64_t valid_pairs(Category c) const;
  int64_t edge_count(Category c) const;
};

// One room of a batch. `room` supplies the building elements' OBBs (the i-th wall
// node is the i-th wall of room.elements, or polygon edge i for rooms that list no
// wall); it may be null for a graph without element nodes. `slots`, if not empty,
// gives the slot id of every graph node.
struct VaeRoom {
  const data::Room* room = nullptr;
  const RelationGraph* graph = nullptr;
  std::vector<int> slots;
};

struct VaeBatchSpec {
  const data::Vocab* vocab = nullptr;
  data::Bounds element_bounds;  // scaling of element OBBs (the stage networks' Normalizer::elements)
  int n_max = 0;                // slot ids lie in [0, n_max); also the slot-code period
  int slot_code_dim = 32;
  bool use_slot_code = true;
  bool harmonic_slot_code = false;  // VaeConfig::slot_code == "harmonic"
  int pad_to = 0;             // N; 0 = the largest node count of the batch
  int pad_multiple = 1;       // with pad_to 0: N rounded up to a multiple of this (fewer distinct shapes)
  bool random_slots = false;  // draw slot ids without replacement from [0, n_max) (rooms without `slots`)
};

// The spec matching a model config (vocabulary size is checked against it).
VaeBatchSpec vae_batch_spec(const VaeConfig& cfg, const data::Vocab& vocab, const data::Bounds& element_bounds);

// Builds the batch. Throws InputError (naming the room) for a furniture label outside
// the vocabulary, more nodes than n_max or pad_to, edges outside the graph, values
// outside their category, edges between the wrong node kinds, two values for one
// (pair, category), bad explicit slots, or element nodes without a room (or more of
// them than the room has). `rng` is drawn from only with random_slots.
VaeBatch make_vae_batch(const std::vector<VaeRoom>& rooms, const VaeBatchSpec& spec, Rng* rng = nullptr);

// The same batch with every target outside `known` ignored: only pairs whose both
// ends are known keep their targets (completion: the partial layout's relations).
// known: (B, N) 0/1.
VaeBatch restrict_targets(const VaeBatch& batch, const Tensor& known);

// The scaled OBB condition (s3, t3, cos, sin) of every element node of `graph`
// (furniture nodes get zeros), in node order.
std::vector<std::array<float, kObbDim>> element_conditions(const data::Room& room, const RelationGraph& graph,
                                                           const data::Bounds& bounds);

}  // namespace caslayout::relation
