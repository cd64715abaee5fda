#include "infer/pipeline.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

#include "core/error.h"
#include "core/parallel.h"
#include "core/random_bits.h"
#include "core/timer.h"
#include "core/var.h"
#include "data/augment.h"
#include "data/raster.h"
#include "diffusion/conditioning.h"
#include "diffusion/guidance.h"
#include "diffusion/sampler.h"
#include "infer/latent_projection.h"
#include "infer/layout_guidance.h"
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

// Where each noised field sits among a slot's W values of the sampler state.
struct StateLayout {
  std::array<int, kNumFields> offset{}, width{};
  int W = 0;
  int at(Field f) const { return offset[static_cast<int>(f)]; }
};

StateLayout state_layout(const diffusion::StageSpec& spec, int V) {
  StateLayout l;
  for (int i = 0; i < kNumFields; ++i) {
    Field f = static_cast<Field>(i);
    l.width[i] = diffusion::field_width(f, V);
    l.offset[i] = l.W;
    if (spec.noised.has(f)) l.W += l.width[i];
  }
  return l;
}

// The sampler state's conditioning: which values are held clean, and their values.
struct HeldValues {
  std::vector<uint8_t> known;
  std::vector<float> values;
  bool anything = false;  // some value is to be generated
};

HeldValues held_values(const ModelSet& ms, const StageModel& sm, const std::vector<SceneState*>& scenes,
                       const StateLayout& l) {
  const diffusion::StageSpec& spec = *sm.spec;
  const int64_t B = static_cast<int64_t>(scenes.size()), N = ms.n_max();
  const size_t numel = static_cast<size_t>(B * N) * static_cast<size_t>(l.W);
  const bool s3 = spec.noised.has(Field::RelLatent);
  HeldValues h;
  h.known.assign(numel, 0);
  h.values.assign(numel, 0.f);
  std::vector<float> tmp(static_cast<size_t>(std::max(ms.vocab().num_node_types(), diffusion::kFeatDims)));
  for (int64_t b = 0; b < B; ++b)
    for (int64_t n = 0; n < N; ++n) {
      const Slot& s = scenes[static_cast<size_t>(b)]->slots[static_cast<size_t>(n)];
      const size_t base = static_cast<size_t>(b * N + n) * l.W;
      for (int i = 0; i < kNumFields; ++i) {
        Field f = static_cast<Field>(i);
        if (!spec.noised.has(f)) continue;
        const bool k = slot_known(sm, s, f);
        h.anything |= !k;
        slot_value(ms, s, f, s3, tmp.data());
        for (int q = 0; q < l.width[i]; ++q) {
          h.known[base + l.offset[i] + q] = k;
          h.values[base + l.offset[i] + q] = k ? tmp[static_cast<size_t>(q)] : 0.f;
        }
      }
    }
  return h;
}

// How many leading slots the network runs on. Trailing slots that neither take part
// in self-attention (slot_mask 0, so every query ignores them as keys, and the S4
// latent context masks them the same way) nor have anything to generate are dropped.
// Slot i keeps PE(i), so the kept slots' predictions equal the full forward's up to
// float rounding (tests/infer: "trimmed padding"). The dropped slots stay in the
// sampler's state with ε = 0 there; HeldClean resets them to their clean values at
// every state change and the sampler is elementwise, so nothing reaches the kept ones.
// S1 denoises its padding slots (they may become objects): nothing to trim there.
int64_t network_slots(const StageContext& cx, const diffusion::StageSpec& spec, const std::vector<SceneState*>& scenes,
                      const StateLayout& l, const std::vector<uint8_t>& known) {
  const int64_t B = static_cast<int64_t>(scenes.size()), N = cx.models.n_max();
  if (!cx.opt.trim_padding || spec.noise_padding_slots) return N;
  int64_t Nr = 1;
  for (int64_t b = 0; b < B; ++b)
    for (int64_t n = N - 1; n >= Nr; --n) {
      const Slot& s = scenes[static_cast<size_t>(b)]->slots[static_cast<size_t>(n)];
      const size_t base = static_cast<size_t>(b * N + n) * l.W;
      bool active = s.occupied();
      for (int q = 0; q < l.W && !active; ++q) active = !known[base + static_cast<size_t>(q)];
      if (active) {
        Nr = n + 1;
        break;
      }
    }
  return Nr;
}

// The network's input over the first Nr slots: the given and held fields filled, the
// noised ones in `noised` (refilled from x_t at every evaluation).
struct StageInput {
  diffusion::DenoiserInput in;
  std::array<Tensor, kNumFields> noised;
};

void make_stage_input(const ModelSet& ms, const diffusion::StageSpec& spec, const std::vector<SceneState*>& scenes,
                      const StateLayout& l, int64_t Nr, StageInput* si) {
  const int64_t B = static_cast<int64_t>(scenes.size());
  diffusion::DenoiserInput& in = si->in;
  for (int i = 0; i < kNumFields; ++i) {
    Field f = static_cast<Field>(i);
    if (!spec.encoded.has(f)) continue;
    Tensor t = Tensor::zeros({B, Nr, l.width[i]});
    if (!spec.noised.has(f)) {
      float* d = t.data();
      for (int64_t b = 0; b < B; ++b)
        for (int64_t n = 0; n < Nr; ++n) {
          const Slot& s = scenes[static_cast<size_t>(b)]->slots[static_cast<size_t>(n)];
          float* out = d + (b * Nr + n) * l.width[i];
          if (spec.given.has(f) || placeholder_filled(s, f)) slot_value(ms, s, f, false, out);
        }
    } else {
      si->noised[i] = t;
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
}

// The network as the sampler's model: x_t's kept slots in, ε̂ out, zero on the trimmed slots.
diffusion::ModelFn<float> stage_model_fn(const StageModel& sm, StageInput& si, const diffusion::DenoiserContext& ctx,
                                         const StateLayout& l, int64_t B, int64_t N, int64_t Nr) {
  return [&sm, &si, &ctx, &l, B, N, Nr](const float* x_t, const diffusion::Level& level, float* out) {
    const size_t BNr = static_cast<size_t>(B * Nr), W = static_cast<size_t>(l.W);
    const size_t kept = static_cast<size_t>(Nr) * W, per_sample = static_cast<size_t>(N) * W;
    for (int i = 0; i < kNumFields; ++i) {
      if (!si.noised[i].defined()) continue;
      float* d = si.noised[i].data();
      for (size_t s = 0; s < BNr; ++s) {
        const size_t b = s / static_cast<size_t>(Nr), n = s % static_cast<size_t>(Nr);
        std::copy_n(x_t + (b * N + n) * W + l.offset[i], l.width[i], d + s * static_cast<size_t>(l.width[i]));
      }
    }
    const int T = sm.schedule->num_train_steps();
    const float tv = static_cast<float>(diffusion::network_time(sm.time_input, level.timestep, T));
    si.in.t.fill(tv);
    diffusion::DenoiserOutput o = sm.net->forward(si.in, &ctx);
    const Tensor& e = o.eps.value();
    CL_CHECK(e.numel() == static_cast<int64_t>(BNr * W), "stage ", sm.spec->name, " predicted ", e.numel(),
             " values, expected ", BNr * W);
    for (int64_t b = 0; b < B; ++b) {
      std::copy_n(e.data() + b * kept, kept, out + b * per_sample);
      std::fill(out + b * per_sample + kept, out + (b + 1) * per_sample, 0.f);
    }
  };
}

diffusion::SamplerConfig stage_sampler_config(const PipelineOptions& opt, const StageModel& sm, bool s3) {
  const bool box = sm.spec->id == diffusion::StageId::Box;
  diffusion::SamplerConfig cfg = box && opt.box_sampler ? *opt.box_sampler : opt.sampler;
  cfg.prediction = sm.prediction;
  // Every field lives in [-1, 1] (one-hots, min-max scaled boxes, cos/sin) or is
  // standardised (S3 latents): clipping x0̂ keeps the early, high-noise estimates
  // (x0̂ = (x_t - σ ε̂)/α with α ~ 0.006 at n = 999) from blowing up the trajectory.
  if (opt.clip_x0) cfg.clip_x0 = true, cfg.clip_range = s3 ? opt.latent_clip : 1.0;
  return cfg;
}

// Completion's guidance of S3: the relation CE of the given objects' latents
// (x̂0 de-standardised) against their relations, through the VAE decoder.
struct RelationGuidance {
  std::unique_ptr<diffusion::X0Guidance<float>> guidance;
  double first_loss = -1;
};

std::unique_ptr<RelationGuidance> relation_guidance(const StageContext& cx, const GuidanceTarget& guide, int64_t N,
                                                    int W, size_t numel) {
  auto rg = std::make_unique<RelationGuidance>();
  const ModelSet& ms = cx.models;
  const auto& st = ms.latent_stats();
  const relation::VaeBatch& tb = guide.target;
  const int L = diffusion::kRelLatentDims;
  relation::RelationVae& vae = ms.vae();
  double* first_loss = &rg->first_loss;
  auto loss_grad = [&st, &tb, &vae, first_loss, N, W, L, numel](const float* x0, float* grad) -> double {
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
    if (*first_loss < 0) *first_loss = loss;
    return loss;
  };
  diffusion::GuidanceConfig gc;
  gc.rule = diffusion::GuidanceRule::Damped;
  gc.weight = cx.opt.guidance_weight;
  gc.data_std = 1.0;  // S3 latents are standardised
  rg->guidance = std::make_unique<diffusion::X0Guidance<float>>(gc, loss_grad, numel);
  return rg;
}

// A class from the one-hot estimate: a free slot may stay empty (None); a listed
// object always gets a class.
void decode_category(const float* c, int C, int none, Slot& s) {
  int best = 0;
  for (int k = 1; k < C; ++k)
    if (c[k] > c[best]) best = k;
  if (s.kind == SlotKind::Free && !(c[none] <= c[best])) {
    s.kind = SlotKind::Empty;
    s.type = none;
  } else {
    if (s.kind == SlotKind::Free) s.kind = SlotKind::Furniture, s.obj = -1;
    s.type = best;
  }
}

// The sampled values of one slot (v: its W values of the final state) into the slot.
void decode_slot(const ModelSet& ms, const StageModel& sm, const StateLayout& l, const float* v, Slot& s) {
  const diffusion::StageSpec& spec = *sm.spec;
  const auto& st = ms.latent_stats();
  auto generated = [&](Field f) { return spec.noised.has(f) && !slot_known(sm, s, f); };
  auto clip = [](float a) { return std::isfinite(a) ? std::max(-1.f, std::min(1.f, a)) : 0.f; };
  if (generated(Field::Category))
    decode_category(v + l.at(Field::Category), ms.vocab().num_classes(), ms.vocab().none_type(), s);
  if (s.kind != SlotKind::Furniture && s.kind != SlotKind::Element) return;
  if (generated(Field::Size))
    for (int q = 0; q < 3; ++q) s.size[q] = clip(v[l.at(Field::Size) + q]);
  if (generated(Field::Feat)) s.feat.assign(v + l.at(Field::Feat), v + l.at(Field::Feat) + diffusion::kFeatDims);
  if (generated(Field::RelLatent)) {
    for (int q = 0; q < diffusion::kRelLatentDims; ++q) {
      float z = v[l.at(Field::RelLatent) + q];
      if (!std::isfinite(z)) z = 0.f;
      s.latent[static_cast<size_t>(q)] = static_cast<float>(z * st.std[static_cast<size_t>(q)] + st.mean[static_cast<size_t>(q)]);
    }
    s.latent_known = true;
  }
  if (generated(Field::Translation))
    for (int q = 0; q < 3; ++q) s.trans[q] = clip(v[l.at(Field::Translation) + q]);
  if (generated(Field::Rotation)) {
    float c = v[l.at(Field::Rotation)], sn = v[l.at(Field::Rotation) + 1];
    float r = std::sqrt(c * c + sn * sn);
    if (!(r > 1e-6f) || !std::isfinite(r)) c = 1.f, sn = 0.f, r = 1.f;
    s.rot = {c / r, sn / r};
  }
  if (spec.noised.has(Field::Translation) || spec.noised.has(Field::Rotation)) s.placed = true;
  if (spec.noised.has(Field::Size)) s.sized = true;
}

void decode_slots(const ModelSet& ms, const StageModel& sm, const StateLayout& l, const std::vector<float>& x,
                  std::vector<SceneState*>& scenes) {
  const int64_t N = ms.n_max();
  for (size_t b = 0; b < scenes.size(); ++b)
    for (int64_t n = 0; n < N; ++n)
      decode_slot(ms, sm, l, x.data() + (static_cast<int64_t>(b) * N + n) * l.W,
                  scenes[b]->slots[static_cast<size_t>(n)]);
}

void record_timing(PipelineResult* result, StageId stage, double seconds, int64_t B, int64_t Nr) {
  auto& timings = result->timings;
  auto it = std::find_if(timings.begin(), timings.end(), [&](const StageTiming& t) { return t.stage == stage; });
  if (it == timings.end()) {
    timings.push_back(StageTiming{stage, 0, 0, 0, 0});
    it = timings.end() - 1;
  }
  it->seconds += seconds;
  it->runs += 1;
  it->scenes += B;
  it->slots += B * Nr;
}

// One stage over a batch of scenes. Returns false when there was nothing to generate.
bool run_stage(const StageContext& cx, const StageModel& sm, std::vector<SceneState*>& scenes,
               const GuidanceTarget* guide, PipelineResult* result) {
  const ModelSet& ms = cx.models;
  const diffusion::StageSpec& spec = *sm.spec;
  const int64_t B = static_cast<int64_t>(scenes.size()), N = ms.n_max();
  const bool s3 = spec.noised.has(Field::RelLatent);
  const StateLayout l = state_layout(spec, ms.vocab().num_node_types());
  const size_t numel = static_cast<size_t>(B * N) * static_cast<size_t>(l.W);
  const HeldValues held = held_values(ms, sm, scenes, l);
  if (!held.anything) return false;
  const int64_t Nr = network_slots(cx, spec, scenes, l, held.known);

  Stopwatch sw;
  NoGradGuard ng;
  const SerialRegion serial(B * Nr <= cx.opt.serial_tokens);
  StageInput si;
  make_stage_input(ms, spec, scenes, l, Nr, &si);
  const diffusion::DenoiserContext ctx = sm.net->encode_context(si.in, /*cache_kv=*/true);
  diffusion::Sampler<float> sampler(*sm.schedule, stage_sampler_config(cx.opt, sm, s3), numel);
  std::vector<uint64_t> seeds;
  for (SceneState* sc : scenes) seeds.push_back(mix64(sc->seed ^ (0x51ED2700ull + static_cast<uint64_t>(spec.id))));
  PerSampleRandom rng(seeds, static_cast<size_t>(N * l.W));
  std::vector<float> x(numel);
  rng.fill_normal(x.data(), numel);

  diffusion::PartialConditioning<float> cond(diffusion::ConditioningMode::HeldClean, held.known, held.values);
  diffusion::SamplerHooks<float> hooks;
  hooks.xt = cond.hook();
  std::unique_ptr<RelationGuidance> rel_guide;
  if (s3 && guide && guide->any && cx.opt.guidance_weight > 0) {
    rel_guide = relation_guidance(cx, *guide, N, l.W, numel);
    hooks.x0 = rel_guide->guidance->hook();
  }
  std::unique_ptr<data::LayoutPenaltyBatch> layout_pb;  // read by the layout guidance while sampling
  std::unique_ptr<diffusion::X0Guidance<float>> layout_guide;
  if (spec.id == diffusion::StageId::Box && cx.opt.layout_guidance > 0) {
    const int t_off = l.at(Field::Translation);
    layout_pb = std::make_unique<data::LayoutPenaltyBatch>(layout_guidance_batch(ms, scenes, N, l.W, t_off, held.known));
    layout_guide = make_layout_guidance(*layout_pb, cx.opt.layout_guidance, l.W, t_off, numel);
    hooks.x0 = layout_guide->hook();
  }
  sampler.run(x.data(), stage_model_fn(sm, si, ctx, l, B, N, Nr), &rng, hooks);
  if (rel_guide) {
    result->guidance_loss_first = rel_guide->first_loss;
    result->guidance_loss_last = rel_guide->guidance->last_loss();
  }
  decode_slots(ms, sm, l, x, scenes);
  record_timing(result, spec.id, sw.seconds(), B, Nr);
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

// Every stage the run needs is loaded and reads the data's floor-mask size; the VAE
// is there when a request needs it.
void check_models(const ModelSet& models, const std::vector<SceneRequest>& requests, const PipelineOptions& opt) {
  for (StageId id : diffusion::all_stages())
    if (opt.runs(id)) {
      const StageModel& sm = models.stage(id);  // throws naming the missing file
      if (sm.model.denoiser.floor_resolution != models.mask_size())
        throw InputError(SourceLoc{sm.path, 0, 0, "/task_header/model_config/floor_plan/resolution"},
                         "the network reads " + std::to_string(sm.model.denoiser.floor_resolution) +
                             " px floor masks, the data header says " + std::to_string(models.mask_size()));
    }
  bool needs_vae = false;
  for (const auto& r : requests) needs_vae |= r.graph != nullptr || (r.guide_relations && opt.guidance_weight > 0);
  needs_vae |= opt.project_latents && opt.runs(StageId::RelationLatent);
  if (needs_vae) models.vae();
}

// Types and sizes are final before S3: the relation graphs are encoded, and S3's
// completion guidance gets its target.
GuidanceTarget prepare_relation_stages(const ModelSet& models, const PipelineOptions& opt, StageId id,
                                       std::vector<SceneState*>& batch) {
  GuidanceTarget guide;
  if (id != StageId::RelationLatent && id != StageId::Box) return guide;
  encode_graph_latents(models, batch, opt.runs(StageId::RelationLatent));
  if (id == StageId::RelationLatent) {
    bool any = false;
    relation::VaeBatch t = guidance_target(models, batch, opt.extractor, &any);
    guide.target = std::move(t);
    guide.any = any;
  }
  if (id == StageId::Box)
    for (SceneState* sc : batch)
      for (const Slot& s : sc->slots)
        if (s.occupied() && !s.latent_known)
          throw InputError(SourceLoc{"", 0, 0, "sample " + sc->uid},
                           "the box stage needs relation latents: run the relation_latent stage or give a graph");
  return guide;
}

// The cascade's stages over one batch of scenes.
void run_batch(const StageContext& cx, std::vector<SceneState*>& batch, PipelineResult* result) {
  for (StageId id : diffusion::all_stages()) {
    if (!cx.opt.runs(id)) continue;
    const StageModel& sm = cx.models.stage(id);
    const GuidanceTarget guide = prepare_relation_stages(cx.models, cx.opt, id, batch);
    const bool ran = run_stage(cx, sm, batch, &guide, result);
    if (ran && id == StageId::RelationLatent && cx.opt.project_latents) project_generated_latents(cx.models, batch);
    if (ran && id == StageId::Property && cx.opt.symmetry_ties)
      for (SceneState* sc : batch) result->symmetry_ties += tie_symmetric_sizes(*sc);
    if (id == StageId::Type)
      for (SceneState* sc : batch) repack(*sc);
  }
}

// Relation refinement of the graph requests' decoded rooms (infer/relation_refine.h).
void refine_graph_scenes(const std::vector<SceneState>& scenes, const PipelineOptions& opt, PipelineResult* result) {
  for (size_t k = 0; k < scenes.size(); ++k) {
    const SceneState& sc = scenes[k];
    if (!sc.req->graph) continue;
    CL_CHECK(opt.extractor != nullptr, "relation refinement needs a relation extractor");
    // The decoded objects come in slot order, which is the keep order too.
    std::vector<uint8_t> keep;
    for (const Slot& s : sc.slots)
      if (s.kind == SlotKind::Furniture) keep.push_back(s.keep);
    const RefineStats st = refine_layout(*sc.req->graph, keep, *opt.extractor, opt.refine, &result->rooms[k]);
    RefineSummary& rs = result->refine;
    rs.seconds += st.seconds;
    rs.scenes += 1;
    rs.applied += st.applied ? 1 : 0;
    rs.edges += st.edges;
    rs.satisfied_before += st.satisfied_before;
    rs.satisfied_after += st.satisfied_after;
    rs.sweeps += st.sweeps;
  }
}

}  // namespace

PipelineResult run_pipeline(const ModelSet& models, const std::vector<SceneRequest>& requests,
                            const PipelineOptions& opt) {
  if (!opt.stage_order_ok()) throw InputError(SourceLoc{"", 0, 0, "stages"}, "the first stage comes after the last");
  if (opt.batch <= 0)
    throw InputError(SourceLoc{"", 0, 0, "PipelineOptions::batch"}, "expected a positive batch size, found " +
                                                                         std::to_string(opt.batch));
  check_models(models, requests, opt);

  // Build every scene first: bad requests fail before anything is sampled.
  std::vector<SceneState> scenes;
  scenes.reserve(requests.size());
  for (size_t k = 0; k < requests.size(); ++k)
    scenes.push_back(make_scene_state(models, requests[k], opt, mix64(opt.seed * 0x100000001B3ull + k)));

  PipelineResult result;
  Stopwatch total;
  StageContext cx{models, opt};
  const size_t bs = static_cast<size_t>(opt.batch), nb = (scenes.size() + bs - 1) / bs;
  for (size_t bi = 0; bi < nb; ++bi) {
    std::vector<SceneState*> batch;
    for (size_t k = bi * bs; k < std::min(scenes.size(), (bi + 1) * bs); ++k) batch.push_back(&scenes[k]);
    run_batch(cx, batch, &result);
    if (opt.progress) {
      *opt.progress << "sample: batch " << bi + 1 << "/" << nb << " (" << batch.size() << " scenes), "
                    << static_cast<int>(total.seconds() * 1000) << " ms so far\n";
      opt.progress->flush();
    }
  }
  for (const SceneState& sc : scenes) result.rooms.push_back(decode_scene(models, sc));
  if (opt.refine.steps > 0) refine_graph_scenes(scenes, opt, &result);
  result.seconds = total.seconds();
  return result;
}

}  // namespace caslayout::infer
