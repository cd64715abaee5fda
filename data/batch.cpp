#include "data/batch.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "data/augment.h"
#include "data/raster.h"

namespace caslayout::data {

BatchSpec make_batch_spec(const DataConfig& cfg, const Normalizer& norm, const std::vector<Room>& train_rooms) {
  BatchSpec s;
  s.vocab = &cfg.vocab;
  s.norm = norm;
  s.max_furniture = cfg.max_furniture;
  s.m_max = cfg.max_elements > 0 ? cfg.max_elements : derive_m_max(train_rooms, cfg.max_elements_percentile);
  if (s.m_max <= 0)
    throw InputError(SourceLoc{cfg.source, 0, 0, "max_elements"},
                     "cannot derive m_max: no training rooms with building elements; set max_elements");
  s.mask_size = cfg.mask_size;
  s.render_size = cfg.render_size;
  s.mask_extent = cfg.mask_extent;
  s.aug = cfg.augment;
  s.config_source = cfg.source;
  return s;
}

NodeBatch make_batch(const std::vector<const Room*>& rooms, const BatchSpec& spec, std::mt19937_64& rng,
                     BatchReport* report) {
  CL_CHECK(spec.vocab != nullptr && spec.m_max > 0 && spec.max_furniture > 0, "make_batch: incomplete BatchSpec");
  const Vocab& vocab = *spec.vocab;
  NodeBatch nb;
  nb.B = static_cast<int>(rooms.size());
  nb.N = spec.n_max();
  nb.V = vocab.num_node_types();
  nb.M = spec.mask_size;
  nb.feat_dim = spec.feat_codes.empty() ? 0 : spec.codes_per_object * spec.code_size;
  const size_t B = nb.B, N = nb.N, V = nb.V, M = nb.M, F = nb.feat_dim;
  nb.type_onehot.assign(B * N * V, 0.f);
  nb.type_index.assign(B * N, vocab.none_type());
  nb.size.assign(B * N * 3, 0.f);
  nb.translation.assign(B * N * 3, 0.f);
  nb.rotation.assign(B * N * 2, 0.f);
  nb.feat.assign(B * N * F, 0.f);
  nb.slot_mask.assign(B * N, 0.f);
  nb.element_mask.assign(B * N, 0.f);
  nb.furniture_mask.assign(B * N, 0.f);
  nb.known_mask.assign(B * N, 0.f);
  nb.floor_mask.assign(B * M * M, 0.f);
  nb.has_floor_plan.assign(B, 1.f);
  nb.rotation_k.assign(B, 0);
  nb.floor_polygons.assign(B, {});
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  for (size_t b = 0; b < B; ++b) {
    const Room& src = *rooms[b];
    nb.uids.push_back(src.uid);
    if (static_cast<int>(src.objects.size()) > spec.max_furniture)
      throw InputError(SourceLoc{"", 0, 0, "room " + src.uid},
                       detail::cat(src.objects.size(), " furniture items exceed the furniture maximum ",
                                   spec.max_furniture, " (n_max = ", spec.n_max(),
                                   spec.config_source.empty() ? "" : ", " + spec.config_source,
                                   "); filter such rooms out or raise max_furniture"));
    int k = 0;
    if (spec.augment && spec.aug.rotate_90) k = static_cast<int>(rng() % 4);
    nb.rotation_k[b] = k;
    Room room = k ? rotate_room(src, k) : src;
    if (static_cast<int>(room.elements.size()) > spec.m_max) {
      int removed = reduce_elements(room, spec.m_max);
      if (report) report->rooms_reduced++, report->elements_removed += removed;
    }
    bool no_plan = spec.augment && unif(rng) < spec.aug.p_no_floor_plan;
    bool mask_some = !no_plan && spec.augment && unif(rng) < spec.aug.p_mask_elements;
    double mask_frac = mask_some ? unif(rng) : 0.0;
    bool completion = spec.augment && unif(rng) < spec.aug.p_completion;
    double known_frac = completion ? unif(rng) : 0.0;
    nb.has_floor_plan[b] = no_plan ? 0.f : 1.f;

    // Slot order: a random permutation (docs/design/cascade.md §8) or identity.
    std::vector<size_t> slot(N);
    std::iota(slot.begin(), slot.end(), 0);
    if (spec.augment && spec.aug.permute_slots) std::shuffle(slot.begin(), slot.end(), rng);
    size_t next = 0;
    auto put = [&](int type, const Obb* obb, const Bounds* bounds, bool element, bool furniture, bool known,
                   const std::string* jid) {
      size_t s = b * N + slot[next++];
      nb.type_onehot[s * V + type] = 1.f;
      nb.type_index[s] = type;
      if (obb) {
        auto t = bounds->scale_translation(*obb), z = bounds->scale_size(*obb);
        for (int q = 0; q < 3; ++q) nb.translation[s * 3 + q] = t[q], nb.size[s * 3 + q] = z[q];
        nb.rotation[s * 2] = static_cast<float>(std::cos(obb->theta));
        nb.rotation[s * 2 + 1] = static_cast<float>(std::sin(obb->theta));
        nb.slot_mask[s] = 1.f;
      }
      nb.element_mask[s] = element ? 1.f : 0.f;
      nb.furniture_mask[s] = furniture ? 1.f : 0.f;
      nb.known_mask[s] = known ? 1.f : 0.f;
      if (F && jid) {
        auto it = spec.feat_codes.find(*jid);
        if (it != spec.feat_codes.end()) {
          for (int c = 0; c < spec.codes_per_object; ++c)
            for (int v = 0; v < spec.code_size; ++v)
              nb.feat[s * F + c * spec.code_size + v] = (v == it->second[c]) ? 1.f : -1.f;
        }
      }
    };
    for (const auto& e : room.elements) {
      // Masked elements (and all of them without a floor plan) become None with a zero OBB.
      bool masked = no_plan || (mask_some && unif(rng) < mask_frac);
      if (masked) put(vocab.none_type(), nullptr, nullptr, false, false, false, nullptr);
      else put(vocab.element_type(e.kind), &e.obb, &spec.norm.elements, true, false, false, nullptr);
    }
    for (const auto& o : room.objects) {
      int t = vocab.class_index(o.label);
      if (t < 0)
        throw InputError(SourceLoc{"", 0, 0, "room " + src.uid},
                         "object class \"" + o.label + "\" is not in the vocabulary " + vocab.source);
      bool known = completion && unif(rng) < known_frac;
      put(t, &o.obb, &spec.norm.furniture, false, true, known, &o.jid);
    }
    while (next < N) put(vocab.none_type(), nullptr, nullptr, false, false, false, nullptr);

    float* fm = &nb.floor_mask[b * M * M];
    if (no_plan || room.floor_polygon.size() < 3) {
      std::fill(fm, fm + M * M, 1.f);
    } else {
      nb.floor_polygons[b] = room.floor_polygon;
      Mask big = rasterize_floor(room.floor_polygon, spec.render_size, spec.mask_extent);
      Mask small = spec.render_size == spec.mask_size ? big : downsample_mask(big, spec.mask_size);
      for (size_t p = 0; p < M * M; ++p) fm[p] = small.pixels[p] ? 1.f : 0.f;
    }
  }
  return nb;
}

std::vector<std::vector<size_t>> epoch_batches(size_t n_rooms, int batch_size, uint64_t seed, uint64_t epoch) {
  CL_CHECK(batch_size > 0, "epoch_batches: batch_size ", batch_size);
  std::vector<size_t> idx(n_rooms);
  std::iota(idx.begin(), idx.end(), 0);
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), static_cast<uint32_t>(epoch),
                    static_cast<uint32_t>(epoch >> 32)};
  std::mt19937_64 rng(seq);
  std::shuffle(idx.begin(), idx.end(), rng);
  std::vector<std::vector<size_t>> out;
  for (size_t i = 0; i < n_rooms; i += batch_size)
    out.emplace_back(idx.begin() + static_cast<long>(i),
                     idx.begin() + static_cast<long>(std::min(n_rooms, i + static_cast<size_t>(batch_size))));
  return out;
}

}  // namespace caslayout::data
