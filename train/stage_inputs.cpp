#include "train/stage_inputs.h"

#include <array>

#include "core/error.h"

namespace caslayout::train {

using diffusion::Field;
using diffusion::kNumFields;

bool element_attribute(Field f) {
  return f == Field::Category || f == Field::Size || f == Field::Translation || f == Field::Rotation;
}

int noised_offset(const diffusion::StageSpec& spec, Field f, int vocab_size) {
  if (!spec.noised.has(f)) return -1;
  int off = 0;
  for (int i = 0; i < static_cast<int>(f); ++i)
    if (spec.noised.has(static_cast<Field>(i))) off += diffusion::field_width(static_cast<Field>(i), vocab_size);
  return off;
}

namespace {

// Ground truth of field f at slot s (B·N flat index) into out[0..w).
void slot_truth(const data::NodeBatch& nb, Field f, size_t s, const Tensor* latent, float* out) {
  switch (f) {
    case Field::Category:
      for (int v = 0; v < nb.V; ++v) out[v] = 2.f * nb.type_onehot[s * nb.V + v] - 1.f;  // ±1 (DS convention)
      return;
    case Field::Size:
      for (int q = 0; q < 3; ++q) out[q] = nb.size[s * 3 + q];
      return;
    case Field::Translation:
      for (int q = 0; q < 3; ++q) out[q] = nb.translation[s * 3 + q];
      return;
    case Field::Rotation:
      for (int q = 0; q < 2; ++q) out[q] = nb.rotation[s * 2 + q];
      return;
    case Field::Feat:
      for (int q = 0; q < diffusion::kFeatDims; ++q) out[q] = nb.feat_dim ? nb.feat[s * nb.feat_dim + q] : 0.f;
      return;
    case Field::RelLatent:
      for (int q = 0; q < diffusion::kRelLatentDims; ++q) out[q] = latent->data()[s * diffusion::kRelLatentDims + q];
      return;
  }
}

bool has_feat_code(const data::NodeBatch& nb, size_t s) {
  if (nb.feat_dim == 0) return false;
  for (int q = 0; q < nb.feat_dim; ++q)
    if (nb.feat[s * nb.feat_dim + q] != 0.f) return true;
  return false;
}

}  // namespace

namespace {

// Channel offsets of the noised block, in Field order (as the denoiser's eps head), and its width W.
int noised_offsets(const diffusion::StageSpec& spec, int vocab_size, std::array<int, kNumFields>* offset) {
  int W = 0;
  for (int i = 0; i < kNumFields; ++i) {
    Field f = static_cast<Field>(i);
    (*offset)[i] = W;
    if (spec.noised.has(f)) W += diffusion::field_width(f, vocab_size);
  }
  CL_CHECK(W == diffusion::noised_width(spec, vocab_size), "noised width");
  return W;
}

// The clean values x0 of the noised block and which of them are valid, noised and kept.
void clean_block(const diffusion::StageSpec& spec, const data::NodeBatch& nb, int vocab_size, const Tensor* latent,
                 const std::array<int, kNumFields>& offset, int W, std::vector<float>* x0,
                 diffusion::ObjectiveMasks* masks) {
  const size_t BN = static_cast<size_t>(nb.B * nb.N);
  x0->assign(BN * W, 0.f);
  masks->noised.assign(BN * W, 0);
  masks->valid.assign(BN * W, 0);
  masks->kept.assign(BN * W, 0);
  std::vector<float> tmp(std::max(vocab_size, diffusion::kFeatDims));
  for (size_t s = 0; s < BN; ++s) {
    const bool element = nb.element_mask[s] > 0.5f, furniture = nb.furniture_mask[s] > 0.5f;
    const bool kept = furniture && nb.known_mask[s] > 0.5f;
    for (int i = 0; i < kNumFields; ++i) {
      Field f = static_cast<Field>(i);
      if (!spec.noised.has(f)) continue;
      const int w = diffusion::field_width(f, vocab_size);
      slot_truth(nb, f, s, latent, tmp.data());
      bool valid = spec.noise_padding_slots ? !element : (furniture || (element && !element_attribute(f)));
      bool noised = !(element && element_attribute(f)) && (f != Field::Feat || has_feat_code(nb, s));
      for (int q = 0; q < w; ++q) {
        size_t j = s * W + offset[i] + q;
        (*x0)[j] = tmp[q];
        masks->valid[j] = valid;
        masks->noised[j] = noised;
        masks->kept[j] = kept;
      }
    }
  }
}

// The network's input: x_t for the noised fields, the truth for the given ones, zero
// placeholders elsewhere (but where the value is known), the masks and the time.
diffusion::DenoiserInput stage_input(const diffusion::StageSpec& spec, const data::NodeBatch& nb, int vocab_size,
                                     const StageObjective& obj, const Var& rel_latent, const Tensor* latent,
                                     const std::array<int, kNumFields>& offset, int W,
                                     const diffusion::ObjectiveBatch<float>& ob) {
  const int64_t B = nb.B, N = nb.N;
  const size_t BN = static_cast<size_t>(B * N);
  diffusion::DenoiserInput in;
  for (int i = 0; i < kNumFields; ++i) {
    Field f = static_cast<Field>(i);
    if (!spec.encoded.has(f)) continue;
    const int w = diffusion::field_width(f, vocab_size);
    if (f == Field::RelLatent && spec.given.has(f)) {
      in.field(f) = rel_latent;  // keeps its graph: co-training backpropagates into the encoder
      continue;
    }
    Tensor v = Tensor::zeros({B, N, w});
    float* d = v.data();
    for (size_t s = 0; s < BN; ++s) {
      float* out = d + s * w;
      if (spec.noised.has(f)) {
        for (int q = 0; q < w; ++q) out[q] = ob.x_t[s * W + offset[i] + q];
      } else if (spec.given.has(f)) {
        slot_truth(nb, f, s, latent, out);
      } else {
        // Zero placeholder, except where the value is known: building elements'
        // own attributes, and completion-kept furniture (docs/design/cascade.md §8).
        const bool element = nb.element_mask[s] > 0.5f;
        const bool kept = nb.furniture_mask[s] > 0.5f && nb.known_mask[s] > 0.5f;
        if ((element && element_attribute(f)) || kept) slot_truth(nb, f, s, latent, out);
      }
    }
    in.field(f) = Var(v);
  }
  // Self-attention: S1 denoises padding slots too, so every slot takes part; later
  // stages see only the room's furniture and elements (None slots were dropped).
  in.slot_mask = spec.noise_padding_slots ? Tensor::full({B, N}, 1.f) : Tensor::from({B, N}, nb.slot_mask);
  in.t = Tensor({B});
  for (int64_t b = 0; b < B; ++b)
    in.t[b] = static_cast<float>(diffusion::network_time(obj.time_input, ob.t[static_cast<size_t>(b)],
                                                         obj.schedule->num_train_steps()));
  in.floor_mask = Tensor::from({B, static_cast<int64_t>(nb.M), static_cast<int64_t>(nb.M)}, nb.floor_mask);
  return in;
}

// The building elements' boxes, the target of the arch head.
void arch_targets(const data::NodeBatch& nb, StageTargets* st) {
  const int64_t B = nb.B, N = nb.N;
  st->arch_target = Tensor::zeros({B, N, diffusion::kArchObbDims});
  st->arch_mask = Tensor::from({B, N}, nb.element_mask);
  float* at = st->arch_target.data();
  for (size_t s = 0; s < static_cast<size_t>(B * N); ++s) {
    if (nb.element_mask[s] <= 0.5f) continue;
    ++st->arch_count;
    for (int q = 0; q < 3; ++q) at[s * 8 + q] = nb.size[s * 3 + q], at[s * 8 + 3 + q] = nb.translation[s * 3 + q];
    at[s * 8 + 6] = nb.rotation[s * 2], at[s * 8 + 7] = nb.rotation[s * 2 + 1];
  }
}

}  // namespace

StageTargets make_stage_targets(const diffusion::StageSpec& spec, const data::NodeBatch& nb, int vocab_size,
                                const StageObjective& obj, const Var& rel_latent, diffusion::RandomSource& noise) {
  CL_CHECK(obj.schedule != nullptr, "make_stage_targets: no schedule");
  CL_CHECK(nb.V == vocab_size, "batch has ", nb.V, " node types, the network ", vocab_size);
  CL_CHECK(nb.feat_dim == 0 || nb.feat_dim == diffusion::kFeatDims, "feature codes of width ", nb.feat_dim,
           ", the networks read ", diffusion::kFeatDims);
  const int64_t B = nb.B, N = nb.N;
  const size_t BN = static_cast<size_t>(B * N);
  const Tensor* latent = nullptr;
  if (spec.encoded.has(Field::RelLatent)) {
    CL_CHECK(rel_latent.defined(), "stage ", spec.name, " reads relation latents and none were given");
    CL_CHECK(rel_latent.value().ndim() == 3 && rel_latent.size(0) == B && rel_latent.size(1) == N &&
                 rel_latent.size(2) == diffusion::kRelLatentDims,
             "relation latents ", rel_latent.shape().str(), " for a batch of (", B, ", ", N, ")");
    latent = &rel_latent.value();
  }
  std::array<int, kNumFields> offset{};
  const int W = noised_offsets(spec, vocab_size, &offset);
  std::vector<float> x0;
  diffusion::ObjectiveMasks masks;
  clean_block(spec, nb, vocab_size, latent, offset, W, &x0, &masks);
  diffusion::ObjectiveBatch<float> ob;
  diffusion::make_training_batch(*obj.schedule, obj.objective, x0.data(), static_cast<size_t>(B), N * W, masks, noise,
                                 &ob);
  if (obj.size_weight != 1.f && spec.noised.has(Field::Size)) {
    const int o = offset[static_cast<int>(Field::Size)];
    for (size_t s = 0; s < BN; ++s)
      for (int q = 0; q < diffusion::field_width(Field::Size, vocab_size); ++q) ob.weight[s * W + o + q] *= obj.size_weight;
  }
  StageTargets st;
  st.t = ob.t;
  st.target = Tensor::from({B, N, W}, ob.target);
  st.weight = Tensor::from({B, N, W}, ob.weight);
  st.x_t = Tensor::from({B, N, W}, ob.x_t);
  for (size_t s = 0; s < BN; ++s)
    for (int c = 0; c < W; ++c)
      if (ob.weight[s * W + c] != 0.f) {
        ++st.valid_slots;
        break;
      }
  st.input = stage_input(spec, nb, vocab_size, obj, rel_latent, latent, offset, W, ob);
  arch_targets(nb, &st);
  return st;
}

}  // namespace caslayout::train
