#include "train/train_data.h"

#include <algorithm>
#include <array>
#include <deque>
#include <memory>
#include <numeric>
#include <random>
#include <sstream>

#include "core/error.h"
#include "data/augment.h"
#include "data/normalize.h"
#include "data/room_loader.h"
#include "relation/graph_noise.h"
#include "relation/relation_config.h"
#include "train/feat_codes.h"
#include "train/seeds.h"

namespace caslayout::train {

namespace {

bool split_in(const std::string& wanted, const std::string& split) {
  std::stringstream ss(wanted);
  for (std::string part; std::getline(ss, part, '+');)
    if (part == split) return true;
  return false;
}

// Moves the N slots of room b of a (B, N, w) array: slot i goes to perm[i].
template <typename T>
void permute_slots(std::vector<T>& a, int b, int N, int w, const std::vector<int>& perm) {
  if (w == 0) return;
  T* base = a.data() + static_cast<size_t>(b) * N * w;
  std::vector<T> old(base, base + static_cast<size_t>(N) * w);
  for (int i = 0; i < N; ++i) std::copy(old.begin() + i * w, old.begin() + (i + 1) * w, base + perm[i] * w);
}

// The room with furniture removed: each object with probability `rate`, at
// least one kept (a room of one object still has its wall edge).
data::Room drop_some_furniture(const data::Room& room, double rate, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  data::Room out = room;
  out.objects.clear();
  for (const auto& o : room.objects)
    if (unif(rng) >= rate) out.objects.push_back(o);
  if (out.objects.empty() && !room.objects.empty())
    out.objects.push_back(room.objects[std::uniform_int_distribution<size_t>(0, room.objects.size() - 1)(rng)]);
  return out;
}

// The room mirrored left/right: X -> -X. A yaw θ becomes −θ (the front axis
// (sin θ, cos θ) mirrors to (−sin θ, cos θ)); the floor polygon's vertices are
// mirrored and reversed so that its winding (and so the walls' inner side) stays.
data::Room mirror_room(const data::Room& room) {
  data::Room r = room;
  auto flip = [](data::Obb& o) {
    o.cx = -o.cx;
    o.theta = -o.theta;
  };
  for (auto& o : r.objects) flip(o.obb);
  for (auto& e : r.elements) flip(e.obb);
  for (auto& v : r.floor_polygon) v[0] = -v[0];
  std::reverse(r.floor_polygon.begin(), r.floor_polygon.end());
  return r;
}

}  // namespace

namespace {

// The model reads what the data config makes (node types, floor masks); returns
// the element slots n_max leaves after the furniture slots.
int element_slots(const TrainConfig& cfg, const data::DataConfig& dc, int64_t n_max) {
  const int V = dc.vocab.num_node_types();
  if (V != cfg.model.denoiser.vocab_size)
    throw InputError(SourceLoc{cfg.model_path, 0, 0, "vocab_size"},
                     detail::cat("the model has vocab_size ", cfg.model.denoiser.vocab_size, ", the ", dc.room_type,
                                 " vocabulary (", dc.vocab.source, ") has ", V, " node types"));
  if (dc.mask_size != cfg.model.denoiser.floor_resolution)
    throw InputError(SourceLoc{cfg.model_path, 0, 0, "floor_plan/resolution"},
                     detail::cat("the model reads ", cfg.model.denoiser.floor_resolution, "² floor masks, the data config ",
                                 dc.source, " makes ", dc.mask_size, "²"));
  const int m_max = static_cast<int>(n_max) - dc.max_furniture;
  if (m_max <= 0)
    throw InputError(SourceLoc{cfg.model_path, 0, 0, "n_max"},
                     detail::cat("n_max = ", n_max, " leaves no slot for building elements after ", dc.max_furniture,
                                 " furniture slots (", dc.source, ")"));
  return m_max;
}

// The rooms of the train and val splits that fit the slots (too many objects:
// dropped; too many elements: reduced), and the counts the log line reports.
struct SplitRooms {
  std::array<std::vector<data::Room>, 2> rooms;  // train, val
  std::vector<data::Room> fit;                   // both, for the normaliser
  size_t read = 0, skipped = 0;
  int too_many = 0, reduced = 0, removed = 0;
};

SplitRooms split_rooms(const TrainConfig& cfg, const data::DataConfig& dc, int m_max, const std::string& train_split,
                       const std::string& val_split) {
  data::LoadOptions lo;
  lo.room_type = cfg.room_type;
  lo.filter = cfg.filter;
  lo.config = &dc;
  data::LoadReport rep;
  std::vector<data::Room> all = data::load_rooms(cfg.data_path, lo, &rep);
  SplitRooms out;
  out.read = all.size();
  out.skipped = rep.skipped.size();
  for (auto& r : all) {
    const bool tr = split_in(train_split, r.split), va = split_in(val_split, r.split);
    if (!tr && !va) continue;
    if (static_cast<int>(r.objects.size()) > dc.max_furniture) {
      ++out.too_many;
      continue;
    }
    out.fit.push_back(r);
    if (static_cast<int>(r.elements.size()) > m_max) {
      ++out.reduced;
      out.removed += data::reduce_elements(r, m_max);
    }
    if (tr) out.rooms[0].push_back(r);
    if (va) out.rooms[1].push_back(std::move(r));
  }
  if (out.rooms[0].empty())
    throw InputError(SourceLoc{cfg.data_path, 0, 0, "split"},
                     detail::cat("no ", cfg.room_type, " rooms of split \"", train_split, "\" in ", cfg.data_path, " (",
                                 out.read, " rooms read, ", out.skipped, " skipped)"));
  return out;
}

}  // namespace

TrainData::TrainData(const TrainConfig& cfg, int64_t n_max, const TrainDataOptions& opt, std::ostream* log)
    : cfg_(cfg) {
  if (opt.quiet) log = nullptr;
  if (cfg.data_config_path.empty()) {
    data_cfg_ = &data::builtin_data_config(cfg.room_type);
  } else {
    owned_cfg_ = std::make_unique<data::DataConfig>(data::load_data_config(cfg.data_config_path));
    data_cfg_ = owned_cfg_.get();
  }
  const data::DataConfig& dc = *data_cfg_;
  const int m_max = element_slots(cfg, dc, n_max);
  const std::string train_split = opt.split_train.empty() ? cfg.train_split : opt.split_train;
  const std::string val_split = opt.split_val.empty() ? cfg.val_split : opt.split_val;
  SplitRooms sr = split_rooms(cfg, dc, m_max, train_split, val_split);
  rooms_[0] = std::move(sr.rooms[0]);
  rooms_[1] = std::move(sr.rooms[1]);
  norm_ = opt.normalizer ? *opt.normalizer
                         : data::fit_normalizer(sr.fit, cfg.room_type + " " + train_split + "+" + val_split + ", " +
                                                            std::to_string(sr.fit.size()) + " rooms of " +
                                                            cfg.data_path);
  spec_ = data::make_batch_spec(dc, norm_, rooms_[0]);
  spec_.m_max = m_max;
  spec_.augment = cfg.augment;
  spec_.aug = cfg.augmentations;
  permute_ = cfg.augment && spec_.aug.permute_slots;
  spec_.aug.permute_slots = false;  // applied in make(), where the slot of each node is known
  if (!cfg.featcodes_path.empty()) attach_feat_codes(cfg.featcodes_path, cfg.room_type, rooms_, 2, spec_, log);

  if (opt.graphs) {
    extractor_ = std::make_unique<relation::RelationExtractor>(relation::load_relation_config(cfg.relations_path));
    for (size_t s = 0; s < 2; ++s)
      for (const auto& r : rooms_[s]) graphs_[s].push_back(extractor_->extract(r, relation::GraphKind::Sparse));
  }
  if (cfg.augment && cfg.p_mirror > 0) {
    for (const auto& r : rooms_[0]) {
      mirrored_.push_back(mirror_room(r));
      if (extractor_) mirrored_graphs_.push_back(extractor_->extract(mirrored_.back(), relation::GraphKind::Sparse));
    }
  }
  if (log) {
    *log << "data: " << cfg.data_path << ": " << rooms_[0].size() << " train, " << rooms_[1].size() << " val rooms ("
         << train_split << " / " << val_split << "); n_max " << n_max << " = " << dc.max_furniture << " furniture + "
         << m_max << " elements";
    if (sr.too_many) *log << "; " << sr.too_many << " rooms with more than " << dc.max_furniture << " objects dropped";
    if (sr.reduced) *log << "; " << sr.reduced << " rooms reduced to " << m_max << " elements (" << sr.removed << " removed)";
    if (sr.skipped) *log << "; " << sr.skipped << " bad rooms skipped by the loader";
    *log << "\n";
  }
}

int64_t TrainData::batches_per_epoch(int batch_size) const {
  const int64_t n = static_cast<int64_t>(rooms_[0].size());
  return n >= batch_size ? n / batch_size : 1;
}

TrainBatch TrainData::train_batch(int64_t step, int batch_size) const {
  const int64_t per_epoch = batches_per_epoch(batch_size);
  const int64_t epoch = step / per_epoch, k = step % per_epoch;
  auto order = data::epoch_batches(rooms_[0].size(), batch_size, derive_seed(cfg_.seed, SeedStream::DataOrder, 0),
                                   static_cast<uint64_t>(epoch));
  return make(Split::Train, order[static_cast<size_t>(k)],
              derive_seed(cfg_.seed, SeedStream::Augment, static_cast<uint64_t>(step)));
}

int TrainData::num_val_batches(int batch_size, int max_batches) const {
  const int64_t n = static_cast<int64_t>(rooms_[1].size());
  const int64_t full = (n + batch_size - 1) / batch_size;
  return static_cast<int>(std::min<int64_t>(full, max_batches));
}

TrainBatch TrainData::val_batch(int index, int batch_size) const {
  const size_t n = rooms_[1].size();
  std::vector<size_t> ids;
  for (size_t i = static_cast<size_t>(index) * batch_size; i < std::min(n, static_cast<size_t>(index + 1) * batch_size); ++i)
    ids.push_back(i);
  CL_CHECK(!ids.empty(), "val batch ", index, " of ", n, " rooms");
  return make(Split::Val, ids, derive_seed(cfg_.seed, SeedStream::ValAugment, static_cast<uint64_t>(index)));
}

TrainBatch TrainData::make(Split s, const std::vector<size_t>& ids, uint64_t seed) const {
  const auto& rooms = rooms_[idx(s)];
  std::vector<const data::Room*> ptrs;
  // Mirror draws come from their own stream, so the other augmentations of a
  // batch are the same with and without mirroring.
  std::mt19937_64 mirror_rng(seed ^ 0x6d6972726f72ULL);
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  // Furniture drop: its own stream too; the rooms live in `dropped` (a deque:
  // stable addresses) until make_batch and tb.rooms have copied them, their
  // graphs in tb.owned_graphs.
  std::mt19937_64 drop_rng(seed ^ 0x64726f70ULL);
  std::deque<data::Room> dropped;
  std::mt19937_64 noise_rng(seed ^ 0x6e6f697365ULL);
  std::mt19937_64 copy_rng(seed ^ 0x636f7079ULL);  // edited copies: own stream, the other draws unchanged
  std::vector<const relation::RelationGraph*> noisy_of;  // per room, with noisy_graph_copies()
  TrainBatch tb;
  std::vector<const relation::RelationGraph*> graph_of;  // per room, with graphs
  const bool graphs = extractor_ != nullptr;
  // Graphs made for this batch live in tb.owned_graphs (shared_ptr: stable when the batch moves).
  auto own = [&](relation::RelationGraph g) {
    tb.owned_graphs.push_back(std::make_shared<const relation::RelationGraph>(std::move(g)));
    return tb.owned_graphs.back().get();
  };
  auto edited = [&](const relation::RelationGraph& g, std::mt19937_64& draws) {
    return own(relation::perturb_relation_values(g, relation::GraphNoise{cfg_.relation_noise_rate}, draws));
  };
  for (size_t i : ids) {
    CL_CHECK(i < rooms.size(), "room ", i, " of ", rooms.size());
    const bool m = s == Split::Train && mirror() && unif(mirror_rng) < cfg_.p_mirror;
    const data::Room* r = m ? &mirrored_[i] : &rooms[i];
    if (graphs) graph_of.push_back(m ? &mirrored_graphs_[i] : &graphs_[idx(s)][i]);
    if (s == Split::Train && drop_furniture() && unif(drop_rng) < cfg_.p_drop_furniture && r->objects.size() > 1) {
      dropped.push_back(drop_some_furniture(*r, cfg_.drop_furniture_rate, drop_rng));
      r = &dropped.back();
      graph_of.back() = own(extractor_->extract(*r, relation::GraphKind::Sparse));
    }
    if (s == Split::Train && relation_noise() && unif(noise_rng) < cfg_.p_relation_noise)
      graph_of.back() = edited(*graph_of.back(), noise_rng);
    if (s == Split::Train && noisy_graph_copies())
      noisy_of.push_back(unif(copy_rng) < cfg_.p_relation_noise ? edited(*graph_of.back(), copy_rng) : graph_of.back());
    ptrs.push_back(r);
  }
  std::mt19937_64 rng(seed);
  tb.seed = seed;
  tb.room_ids = ids;
  tb.nodes = data::make_batch(ptrs, spec_, rng);
  data::NodeBatch& nb = tb.nodes;
  const int B = nb.B, N = nb.N;
  for (int b = 0; b < B; ++b) {
    const data::Room& src = *ptrs[static_cast<size_t>(b)];
    tb.rooms.push_back(nb.rotation_k[b] ? data::rotate_room(src, nb.rotation_k[b]) : src);
    // make_batch's layout without permutation: elements 0..m-1, furniture m..m+n-1, padding.
    std::vector<int> perm(N);
    std::iota(perm.begin(), perm.end(), 0);
    if (permute_) std::shuffle(perm.begin(), perm.end(), rng);
    if (permute_) {
      permute_slots(nb.type_onehot, b, N, nb.V, perm);
      permute_slots(nb.type_index, b, N, 1, perm);
      permute_slots(nb.size, b, N, 3, perm);
      permute_slots(nb.translation, b, N, 3, perm);
      permute_slots(nb.rotation, b, N, 2, perm);
      permute_slots(nb.feat, b, N, nb.feat_dim, perm);
      permute_slots(nb.slot_mask, b, N, 1, perm);
      permute_slots(nb.element_mask, b, N, 1, perm);
      permute_slots(nb.furniture_mask, b, N, 1, perm);
      permute_slots(nb.known_mask, b, N, 1, perm);
    }
    if (!graphs) continue;
    const relation::RelationGraph& g = *graph_of[static_cast<size_t>(b)];
    std::vector<int> slots;
    for (int pos : graph_node_positions(src, g, N)) slots.push_back(perm[size_t(pos)]);
    tb.graphs.push_back(&g);
    if (!noisy_of.empty()) tb.noisy_graphs.push_back(noisy_of[static_cast<size_t>(b)]);
    tb.graph_slots.push_back(std::move(slots));
  }
  return tb;
}

std::vector<int> graph_node_positions(const data::Room& room, const relation::RelationGraph& g, int N) {
  const int m = static_cast<int>(room.elements.size());
  std::vector<int> of_kind[3];  // room.elements indices of the walls, doors and windows, in order
  for (int i = 0; i < m; ++i) of_kind[static_cast<int>(room.elements[size_t(i)].kind)].push_back(i);
  int next_free = m + static_cast<int>(room.objects.size());
  std::vector<int> pos_of;
  pos_of.reserve(g.nodes.size());
  for (const auto& node : g.nodes) {
    int pos = -1;
    if (node.kind == relation::NodeKind::Furniture) {
      pos = m + node.source;
    } else {
      const data::ElementKind k = node.kind == relation::NodeKind::Wall   ? data::ElementKind::Wall
                                  : node.kind == relation::NodeKind::Door ? data::ElementKind::Door
                                                                          : data::ElementKind::Window;
      const auto& list = of_kind[static_cast<int>(k)];
      if (node.source >= 0 && size_t(node.source) < list.size()) pos = list[size_t(node.source)];
      else if (k != data::ElementKind::Wall || !list.empty())
        throw InputError(SourceLoc{"", 0, 0, "room " + room.uid},
                         detail::cat("graph node ", node.id, " stands for ", data::element_kind_name(k), " ",
                                     node.source, " but the room lists ", list.size()));
    }
    if (pos < 0) {  // a wall from the floor polygon: no element slot of its own
      if (next_free >= N)
        throw InputError(SourceLoc{"", 0, 0, "room " + room.uid},
                         detail::cat("the relation graph has ", g.nodes.size(), " nodes, more than the ", N, " slots"));
      pos = next_free++;
    }
    CL_CHECK(pos >= 0 && pos < N, "graph node ", node.id, " at position ", pos);
    pos_of.push_back(pos);
  }
  return pos_of;
}

}  // namespace caslayout::train
