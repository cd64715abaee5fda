#include "infer/pipeline.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

#include "core/error.h"
#include "core/parallel.h"
#include "core/timer.h"
#include "core/var.h"
#include "data/augment.h"
#include "data/raster.h"
#include "diffusion/conditioning.h"
#include "diffusion/guidance.h"
#include "infer/layout_guidance.h"
#include "diffusion/sampler.h"
#include "infer/scene_state.h"
#include "relation/vae_batch.h"
#include "relation/vae_loss.h"

namespace caslayout::infer {

using diffusion::Field;
using diffusion::kNumFields;
using diffusion::StageId;

namespace {

// Sample k's noise comes from its own generator, so it does not depend on the batch.
class PerSampleRandom final : public diffusion::RandomSource {
 public:
  PerSampleRandom(const std::vector<uint64_t>& seeds, size_t per_sample) : per_(per_sample) {
    for (uint64_t s : seeds) gens_.push_back(std::make_unique<diffusion::SeededRandom>(s));
  }
  void fill_normal(double* out, size_t n) override { fill(out, n); }
  void fill_normal(float* out, size_t n) override { fill(out, n); }
  uint64_t uniform_index(uint64_t n) override { return gens_[0]->uniform_index(n); }

 private:
  template <typename T>
  void fill(T* out, size_t n) {
    CL_CHECK(n == per_ * gens_.size(), "PerSampleRandom: a fill of ", n, " values, expected ", per_ * gens_.size());
    for (size_t b = 0; b < gens_.size(); ++b) gens_[b]->fill_normal(out + b * per_, per_);
  }
  size_t per_;
  std::vector<std::unique_ptr<diffusion::SeededRandom>> gens_;
};

uint64_t mix64(uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

bool element_attribute(Field f) {
  return f == Field::Category || f == Field::Size || f == Field::Translation || f == Field::Rotation;
}

uint8_t keep_bit(Field f) {
  switch (f) {
    case Field::Category: return kKeepType;
    case Field::Size: return kKeepSize;
    case Field::Translation: return kKeepPosition;
    case Field::Rotation: return kKeepRotation;
    default: return 0;
  }
}

struct StageContext {
  const ModelSet& models;
  const PipelineOptions& opt;
};

// The clean value of field f at a slot (the training's slot_truth) into out[0..w).
void slot_value(const ModelSet& ms, const Slot& s, Field f, bool standardised_latent, float* out) {
  const data::Vocab& v = ms.vocab();
  const int V = v.num_node_types();
  switch (f) {
    case Field::Category: {
      const int t = (s.kind == SlotKind::Element || s.kind == SlotKind::Furniture) ? s.type : v.none_type();
      for (int c = 0; c < V; ++c) out[c] = c == t ? 1.f : -1.f;
      return;
    }
    case Field::Size:
      for (int q = 0; q < 3; ++q) out[q] = s.occupied() ? s.size[q] : 0.f;
      return;
    case Field::Translation:
      for (int q = 0; q < 3; ++q) out[q] = s.occupied() ? s.trans[q] : 0.f;
      return;
    case Field::Rotation:
      for (int q = 0; q < 2; ++q) out[q] = s.occupied() ? s.rot[q] : 0.f;
      return;
    case Field::Feat:
      for (int q = 0; q < diffusion::kFeatDims; ++q) out[q] = s.feat.empty() ? 0.f : s.feat[static_cast<size_t>(q)];
      return;
    case Field::RelLatent: {
      const auto& st = ms.latent_stats();
      for (int q = 0; q < diffusion::kRelLatentDims; ++q) {
        float raw = s.occupied() && s.latent_known ? s.latent[static_cast<size_t>(q)] : 0.f;
        if (!s.occupied() || !s.latent_known) raw = 0.f;
        out[q] = standardised_latent && s.occupied() && s.latent_known && !st.mean.empty()
                     ? static_cast<float>((raw - st.mean[static_cast<size_t>(q)]) / st.std[static_cast<size_t>(q)])
                     : raw;
      }
      return;
    }
  }
}

// Whether field f of a slot is known (held clean) in a stage run.
bool slot_known(const StageModel& sm, const Slot& s, Field f) {
  switch (s.kind) {
    case SlotKind::Empty: return true;
    case SlotKind::Free: return f != Field::Category;
    case SlotKind::Element: return f == Field::RelLatent ? s.latent_known : (element_attribute(f) || f == Field::Feat);
    case SlotKind::Furniture:
      if (f == Field::Feat) return !sm.feat_trained;
      if (f == Field::RelLatent) return s.latent_known;
      return (s.keep & keep_bit(f)) != 0;
  }
  return true;
}

// Fills a zero placeholder: elements' own attributes and kept attributes of objects.
bool placeholder_filled(const Slot& s, Field f) {
  if (s.kind == SlotKind::Element) return element_attribute(f);
  if (s.kind == SlotKind::Furniture) return (s.keep & keep_bit(f)) != 0;
  return false;
}

struct GuidanceTarget {
  relation::VaeBatch target;  // restricted to the given objects and elements
  bool any = false;
};

// One stage over a batch of scenes. Returns false when there was nothing to generate.
bool run_stage(const StageContext& cx, const StageModel& sm, std::vector<SceneState*>& scenes,
               const GuidanceTarget* guide, PipelineResult* result) {
  const ModelSet& ms = cx.models;
  const diffusion::StageSpec& spec = *sm.spec;
  const int V = ms.vocab().num_node_types();
  const int64_t B = static_cast<int64_t>(scenes.size()), N = ms.n_max();
  const size_t BN = static_cast<size_t>(B * N);
  const bool s3 = spec.noised.has(Field::RelLatent);

  std::array<int, kNumFields> offset{}, width{};
  int W = 0;
  for (int i = 0; i < kNumFields; ++i) {
    Field f = static_cast<Field>(i);
    width[i] = diffusion::field_width(f, V);
    offset[i] = W;
    if (spec.noised.has(f)) W += width[i];
  }
  const size_t numel = BN * static_cast<size_t>(W);
  std::vector<uint8_t> known(numel, 0);
  std::vector<float> values(numel, 0.f);
  std::vector<float> tmp(static_cast<size_t>(std::max(V, diffusion::kFeatDims)));
  bool anything = false;
  for (int64_t b = 0; b < B; ++b)
    for (int64_t n = 0; n < N; ++n) {
      const Slot& s = scenes[static_cast<size_t>(b)]->slots[static_cast<size_t>(n)];
      const size_t base = static_cast<size_t>(b * N + n) * W;
      for (int i = 0; i < kNumFields; ++i) {
        Field f = static_cast<Field>(i);
        if (!spec.noised.has(f)) continue;
        const bool k = slot_known(sm, s, f);
        anything |= !k;
        slot_value(ms, s, f, s3, tmp.data());
        for (int q = 0; q < width[i]; ++q) {
          known[base + offset[i] + q] = k;
          values[base + offset[i] + q] = k ? tmp[static_cast<size_t>(q)] : 0.f;
        }
      }
    }
  if (!anything) return false;

  // The network runs on the first Nr slots only: trailing slots that neither take part
  // in self-attention (slot_mask 0, so every query ignores them as keys, and the S4
  // latent context masks them the same way) nor have anything to generate are dropped.
  // Slot i keeps PE(i), so the kept slots' predictions equal the full forward's up to
  // float rounding (tests/infer: "trimmed padding"). The dropped slots stay in the
  // sampler's state with ε = 0 there; HeldClean resets them to their clean values at
  // every state change and the sampler is elementwise, so nothing reaches the kept ones.
  // S1 denoises its padding slots (they may become objects): nothing to trim there.
  int64_t Nr = N;
  if (cx.opt.trim_padding && !spec.noise_padding_slots) {
    Nr = 1;
    for (int64_t b = 0; b < B; ++b)
      for (int64_t n = N - 1; n >= Nr; --n) {
        const Slot& s = scenes[static_cast<size_t>(b)]->slots[static_cast<size_t>(n)];
        const size_t base = static_cast<size_t>(b * N + n) * W;
        bool active = s.occupied();
        for (int q = 0; q < W && !active; ++q) active = !known[base + static_cast<size_t>(q)];
        if (active) {
          Nr = n + 1;
          break;
        }
      }
  }
  const size_t BNr = static_cast<size_t>(B * Nr);

  Stopwatch sw;
  NoGradGuard ng;
  const SerialRegion serial(static_cast<int64_t>(BNr) <= cx.opt.serial_tokens);
  diffusion::DenoiserInput in;
  std::array<Tensor, kNumFields> noised_buf;
  for (int i = 0; i < kNumFields; ++i) {
    Field f = static_cast<Field>(i);
    if (!spec.encoded.has(f)) continue;
    Tensor t = Tensor::zeros({B, Nr, width[i]});
    if (!spec.noised.has(f)) {
      float* d = t.data();
      for (int64_t b = 0; b < B; ++b)
        for (int64_t n = 0; n < Nr; ++n) {
          const Slot& s = scenes[static_cast<size_t>(b)]->slots[static_cast<size_t>(n)];
          float* out = d + (b * Nr + n) * width[i];
          if (spec.given.has(f) || placeholder_filled(s, f)) slot_value(ms, s, f, false, out);
        }
    } else {
      noised_buf[i] = t;
    }
    in.field(f) = Var(t);
  }
  in.slot_mask = Tensor::zeros({B, Nr});
  for (int64_t b = 0; b < B; ++b)
    for (int64_t n = 0; n < Nr; ++n) {
      const Slot& s = scenes[static_cast<size_t>(b)]->slots[static_cast<size_t>(n)];
      in.slot_mask[b * Nr + n] = (spec.noise_padding_slots || s.occupied()) ? 1.f : 0.f;
    }
  const int64_t M = ms.mask_size();
  in.floor_mask = Tensor({B, M, M});
  for (int64_t b = 0; b < B; ++b)
    std::copy(scenes[static_cast<size_t>(b)]->floor.begin(), scenes[static_cast<size_t>(b)]->floor.end(),
              in.floor_mask.data() + b * M * M);
  in.t = Tensor::zeros({B});
  const diffusion::DenoiserContext ctx = sm.net->encode_context(in, /*cache_kv=*/true);

  diffusion::SamplerConfig cfg = cx.opt.sampler;
  cfg.prediction = sm.prediction;
  // Every field lives in [-1, 1] (one-hots, min-max scaled boxes, cos/sin) or is
  // standardised (S3 latents): clipping x0̂ keeps the early, high-noise estimates
  // (x0̂ = (x_t - σ ε̂)/α with α ~ 0.006 at n = 999) from blowing up the trajectory.
  if (cx.opt.clip_x0) cfg.clip_x0 = true, cfg.clip_range = s3 ? cx.opt.latent_clip : 1.0;
  diffusion::Sampler<float> sampler(*sm.schedule, cfg, numel);
  std::vector<uint64_t> seeds;
  for (SceneState* sc : scenes) seeds.push_back(mix64(sc->seed ^ (0x51ED2700ull + static_cast<uint64_t>(spec.id))));
  PerSampleRandom rng(seeds, static_cast<size_t>(N * W));
  std::vector<float> x(numel);
  rng.fill_normal(x.data(), numel);

  const int T = sm.schedule->num_train_steps();
  const size_t kept = static_cast<size_t>(Nr) * W, per_sample = static_cast<size_t>(N) * W;
  auto model = [&](const float* x_t, const diffusion::Level& level, float* out) {
    for (int i = 0; i < kNumFields; ++i) {
      if (!noised_buf[i].defined()) continue;
      float* d = noised_buf[i].data();
      for (size_t s = 0; s < BNr; ++s) {
        const size_t b = s / static_cast<size_t>(Nr), n = s % static_cast<size_t>(Nr);
        std::copy_n(x_t + (b * N + n) * W + offset[i], width[i], d + s * static_cast<size_t>(width[i]));
      }
    }
    const float tv = static_cast<float>(diffusion::network_time(sm.time_input, level.timestep, T));
    in.t.fill(tv);
    diffusion::DenoiserOutput o = sm.net->forward(in, &ctx);
    const Tensor& e = o.eps.value();
    CL_CHECK(e.numel() == static_cast<int64_t>(BNr) * W, "stage ", spec.name, " predicted ", e.numel(),
             " values, expected ", BNr * W);
    for (int64_t b = 0; b < B; ++b) {
      std::copy_n(e.data() + b * kept, kept, out + b * per_sample);
      std::fill(out + b * per_sample + kept, out + (b + 1) * per_sample, 0.f);
    }
  };
  diffusion::PartialConditioning<float> cond(diffusion::ConditioningMode::HeldClean, known, values);
  diffusion::SamplerHooks<float> hooks;
  hooks.xt = cond.hook();

  std::unique_ptr<diffusion::X0Guidance<float>> guidance;
  double first_loss = -1;
  if (s3 && guide && guide->any && cx.opt.guidance_weight > 0) {
    const auto& st = ms.latent_stats();
    const relation::VaeBatch& tb = guide->target;
    const int L = diffusion::kRelLatentDims;
    relation::RelationVae& vae = ms.vae();
    auto loss_grad = [&, L](const float* x0, float* grad) -> double {
      Tensor z = Tensor::zeros({tb.B, tb.N, L});
      for (int b = 0; b < tb.B; ++b)
        for (int k = 0; k < tb.N; ++k) {
          const int32_t slot = tb.slot[b * tb.N + k];
          if (slot < 0) continue;
          for (int l = 0; l < L; ++l)
            z[(b * tb.N + k) * L + l] =
                static_cast<float>(x0[(b * N + slot) * W + l] * st.std[static_cast<size_t>(l)] + st.mean[static_cast<size_t>(l)]);
        }
      double loss = 0;
      Tensor g = relation::relation_ce_latent_grad(vae, z, tb, &loss);
      std::fill(grad, grad + numel, 0.f);
      for (int b = 0; b < tb.B; ++b)
        for (int k = 0; k < tb.N; ++k) {
          const int32_t slot = tb.slot[b * tb.N + k];
          if (slot < 0) continue;
          for (int l = 0; l < L; ++l)
            grad[(b * N + slot) * W + l] = static_cast<float>(g[(b * tb.N + k) * L + l] * st.std[static_cast<size_t>(l)]);
        }
      if (first_loss < 0) first_loss = loss;
      return loss;
    };
    diffusion::GuidanceConfig gc;
    gc.rule = diffusion::GuidanceRule::Damped;
    gc.weight = cx.opt.guidance_weight;
    gc.data_std = 1.0;  // S3 latents are standardised
    guidance = std::make_unique<diffusion::X0Guidance<float>>(gc, loss_grad, numel);
    hooks.x0 = guidance->hook();
  }
  std::unique_ptr<data::LayoutPenaltyBatch> layout_pb;  // read by the layout guidance while sampling
  if (spec.id == diffusion::StageId::Box && cx.opt.layout_guidance > 0) {
    const int t_off = offset[static_cast<int>(Field::Translation)];
    layout_pb = std::make_unique<data::LayoutPenaltyBatch>(layout_guidance_batch(ms, scenes, N, W, t_off, known));
    guidance = make_layout_guidance(*layout_pb, cx.opt.layout_guidance, W, t_off, numel);
    hooks.x0 = guidance->hook();
  }
  sampler.run(x.data(), model, &rng, hooks);
  if (guidance && s3) {
    result->guidance_loss_first = first_loss;
    result->guidance_loss_last = guidance->last_loss();
  }

  // Decode into the slots.
  const auto& st = ms.latent_stats();
  const int C = ms.vocab().num_classes(), none = ms.vocab().none_type();
  for (int64_t b = 0; b < B; ++b) {
    SceneState& sc = *scenes[static_cast<size_t>(b)];
    for (int64_t n = 0; n < N; ++n) {
      Slot& s = sc.slots[static_cast<size_t>(n)];
      const float* v = x.data() + static_cast<size_t>(b * N + n) * W;
      auto clip = [](float a) { return std::isfinite(a) ? std::max(-1.f, std::min(1.f, a)) : 0.f; };
      if (spec.noised.has(Field::Category) && !slot_known(sm, s, Field::Category)) {
        const float* c = v + offset[static_cast<int>(Field::Category)];
        int best = 0;
        for (int k = 1; k < C; ++k)
          if (c[k] > c[best]) best = k;
        // A free slot may stay empty (None); a listed object always gets a class.
        if (s.kind == SlotKind::Free && !(c[none] <= c[best])) {
          s.kind = SlotKind::Empty;
          s.type = none;
        } else {
          if (s.kind == SlotKind::Free) s.kind = SlotKind::Furniture, s.obj = -1;
          s.type = best;
        }
      }
      if (s.kind != SlotKind::Furniture && s.kind != SlotKind::Element) continue;
      if (spec.noised.has(Field::Size) && !slot_known(sm, s, Field::Size))
        for (int q = 0; q < 3; ++q) s.size[q] = clip(v[offset[static_cast<int>(Field::Size)] + q]);
      if (spec.noised.has(Field::Feat) && !slot_known(sm, s, Field::Feat))
        s.feat.assign(v + offset[static_cast<int>(Field::Feat)], v + offset[static_cast<int>(Field::Feat)] + diffusion::kFeatDims);
      if (spec.noised.has(Field::RelLatent) && !slot_known(sm, s, Field::RelLatent)) {
        for (int q = 0; q < diffusion::kRelLatentDims; ++q) {
          float z = v[offset[static_cast<int>(Field::RelLatent)] + q];
          if (!std::isfinite(z)) z = 0.f;
          s.latent[static_cast<size_t>(q)] =
              static_cast<float>(z * st.std[static_cast<size_t>(q)] + st.mean[static_cast<size_t>(q)]);
        }
        s.latent_known = true;
      }
      if (spec.noised.has(Field::Translation) && !slot_known(sm, s, Field::Translation))
        for (int q = 0; q < 3; ++q) s.trans[q] = clip(v[offset[static_cast<int>(Field::Translation)] + q]);
      if (spec.noised.has(Field::Rotation) && !slot_known(sm, s, Field::Rotation)) {
        float c = v[offset[static_cast<int>(Field::Rotation)]], sn = v[offset[static_cast<int>(Field::Rotation)] + 1];
        float r = std::sqrt(c * c + sn * sn);
        if (!(r > 1e-6f) || !std::isfinite(r)) c = 1.f, sn = 0.f, r = 1.f;
        s.rot = {c / r, sn / r};
      }
      if (spec.noised.has(Field::Translation) || spec.noised.has(Field::Rotation)) s.placed = true;
      if (spec.noised.has(Field::Size)) s.sized = true;
    }
  }
  auto& timings = result->timings;
  auto it = std::find_if(timings.begin(), timings.end(), [&](const StageTiming& t) { return t.stage == spec.id; });
  if (it == timings.end()) {
    timings.push_back(StageTiming{spec.id, 0, 0, 0, 0});
    it = timings.end() - 1;
  }
  it->seconds += sw.seconds();
  it->runs += 1;
  it->scenes += B;
  it->slots += B * Nr;
  return true;
}

// After S2 on a graph request: the symmetric ties of symmetry_tie_sources. Each
// group takes the property of its size_medoid (the root first, so a pair takes the
// reference's). One outlying draw among six dining chairs then no longer sets the
// size of all six (a 1.5 m wide chair set seen in the dining-room test samples).
// Returns the objects that took another's property.
int tie_symmetric_sizes(SceneState& sc) {
  if (!sc.req->graph) return 0;
  const std::vector<int> src = symmetry_tie_sources(*sc.req->graph, sc.req->objects);
  std::vector<int> slot_of(src.size(), -1);
  for (size_t n = 0; n < sc.slots.size(); ++n) {
    const Slot& s = sc.slots[n];
    if (s.kind == SlotKind::Furniture && s.obj >= 0) slot_of[static_cast<size_t>(s.obj)] = static_cast<int>(n);
  }
  // Groups: root -> its sized member slots, the root's own first.
  std::vector<std::vector<Slot*>> groups(src.size());
  auto sized_slot = [&](size_t k) -> Slot* {
    if (slot_of[k] < 0) return nullptr;
    Slot* s = &sc.slots[static_cast<size_t>(slot_of[k])];
    return s->sized ? s : nullptr;
  };
  for (size_t k = 0; k < src.size(); ++k) {
    if (src[k] < 0) continue;
    const size_t root = static_cast<size_t>(src[k]);
    Slot* r = sized_slot(root);
    Slot* m = sized_slot(k);
    if (!r || !m) continue;
    if (groups[root].empty()) groups[root].push_back(r);
    groups[root].push_back(m);
  }
  int tied = 0;
  for (auto& grp : groups) {
    if (grp.size() < 2) continue;
    std::vector<std::array<float, 3>> sizes;
    for (const Slot* s : grp) sizes.push_back(s->size);
    const Slot* pick = grp[static_cast<size_t>(size_medoid(sizes))];
    const std::array<float, 3> size = pick->size;
    const std::vector<float> feat = pick->feat;
    for (Slot* s : grp) {
      if (s == pick) continue;
      s->size = size;
      s->feat = feat;
      ++tied;
    }
  }
  return tied;
}

bool in_range(StageId id, const PipelineOptions& opt) {
  return static_cast<int>(id) >= static_cast<int>(opt.first) && static_cast<int>(id) <= static_cast<int>(opt.last);
}

}  // namespace

PipelineResult run_pipeline(const ModelSet& models, const std::vector<SceneRequest>& requests,
                            const PipelineOptions& opt) {
  if (static_cast<int>(opt.first) > static_cast<int>(opt.last))
    throw InputError(SourceLoc{"", 0, 0, "stages"}, "the first stage comes after the last");
  if (opt.batch <= 0) throw InputError(SourceLoc{"", 0, 0, "--batch"}, "expected a positive batch size");
  for (StageId id : diffusion::all_stages())
    if (in_range(id, opt)) {
      const StageModel& sm = models.stage(id);  // throws naming the missing file
      if (sm.model.denoiser.floor_resolution != models.mask_size())
        throw InputError(SourceLoc{sm.path, 0, 0, "/task_header/model_config/floor_plan/resolution"},
                         "the network reads " + std::to_string(sm.model.denoiser.floor_resolution) +
                             " px floor masks, the data header says " + std::to_string(models.mask_size()));
    }
  bool needs_vae = false;
  for (const auto& r : requests) needs_vae |= r.graph != nullptr || (r.guide_relations && opt.guidance_weight > 0);
  if (needs_vae) models.vae();

  // Build every scene first: bad requests fail before anything is sampled.
  std::vector<SceneState> scenes;
  scenes.reserve(requests.size());
  for (size_t k = 0; k < requests.size(); ++k)
    scenes.push_back(make_scene_state(models, requests[k], opt, mix64(opt.seed * 0x100000001B3ull + k)));

  PipelineResult result;
  Stopwatch total;
  StageContext cx{models, opt};
  const size_t nb = (scenes.size() + static_cast<size_t>(opt.batch) - 1) / static_cast<size_t>(opt.batch);
  for (size_t bi = 0; bi < nb; ++bi) {
    std::vector<SceneState*> batch;
    for (size_t k = bi * static_cast<size_t>(opt.batch); k < std::min(scenes.size(), (bi + 1) * static_cast<size_t>(opt.batch)); ++k)
      batch.push_back(&scenes[k]);
    for (StageId id : diffusion::all_stages()) {
      if (!in_range(id, opt)) continue;
      const StageModel& sm = models.stage(id);
      GuidanceTarget guide;
      if (id == StageId::RelationLatent || id == StageId::Box) {
        // Types and sizes are final here: relation graphs can be encoded.
        encode_graph_latents(models, batch, in_range(StageId::RelationLatent, opt));
        if (id == StageId::RelationLatent) {
          bool any = false;
          relation::VaeBatch t = guidance_target(models, batch, opt.extractor, &any);
          guide.target = std::move(t);
          guide.any = any;
        }
      }
      if (id == StageId::Box)
        for (SceneState* sc : batch)
          for (const Slot& s : sc->slots)
            if (s.occupied() && !s.latent_known)
              throw InputError(SourceLoc{"", 0, 0, "sample " + sc->uid},
                               "the box stage needs relation latents: run the relation_latent stage or give a graph");
      const bool ran = run_stage(cx, sm, batch, &guide, &result);
      if (ran && id == StageId::Property && opt.symmetry_ties)
        for (SceneState* sc : batch) result.symmetry_ties += tie_symmetric_sizes(*sc);
      if (id == StageId::Type)
        for (SceneState* sc : batch) repack(*sc);
    }
    if (opt.progress) {
      *opt.progress << "sample: batch " << bi + 1 << "/" << nb << " (" << batch.size() << " scenes), "
                    << static_cast<int>(total.seconds() * 1000) << " ms so far\n";
      opt.progress->flush();
    }
  }
  for (const SceneState& sc : scenes) result.rooms.push_back(decode_scene(models, sc));
  if (opt.refine.steps > 0) {
    for (size_t k = 0; k < scenes.size(); ++k) {
      const SceneState& sc = scenes[k];
      if (!sc.req->graph) continue;
      CL_CHECK(opt.extractor != nullptr, "relation refinement needs a relation extractor");
      // The decoded objects come in slot order, which is the keep order too.
      std::vector<uint8_t> keep;
      for (const Slot& s : sc.slots)
        if (s.kind == SlotKind::Furniture) keep.push_back(s.keep);
      const RefineStats st = refine_layout(*sc.req->graph, keep, *opt.extractor, opt.refine, &result.rooms[k]);
      RefineSummary& rs = result.refine;
      rs.seconds += st.seconds;
      rs.scenes += 1;
      rs.applied += st.applied ? 1 : 0;
      rs.edges += st.edges;
      rs.satisfied_before += st.satisfied_before;
      rs.satisfied_after += st.satisfied_after;
      rs.sweeps += st.sweeps;
    }
  }
  result.seconds = total.seconds();
  return result;
}

}  // namespace caslayout::infer
