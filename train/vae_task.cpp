#include "train/vae_task.h"

#include <cmath>

#include "core/error.h"
#include "core/ops/elementwise.h"
#include "diffusion/fields.h"

namespace caslayout::train {

relation::VaeConfig resolve_vae_config(const TrainConfig& cfg) {
  nlohmann::json j = cfg.vae;
  const int V = cfg.model.denoiser.vocab_size;
  const int n_max = static_cast<int>(cfg.model.denoiser.n_max);
  for (auto [key, want] : {std::pair<const char*, int>{"vocab_size", V}, {"n_max", n_max}}) {
    if (j.contains(key) && j[key] != want)
      throw InputError(SourceLoc{cfg.source, 0, 0, std::string("/vae/") + key},
                       detail::cat("the VAE must match the model config (", cfg.model_path, ": ", key, " = ", want,
                                   "), got ", j[key].dump()));
    j[key] = want;
  }
  relation::VaeConfig vc = relation::vae_config_from_json(j, cfg.source + " /vae");
  relation::validate(vc, cfg.source + " /vae");
  if (vc.latent_dim != diffusion::kRelLatentDims)
    throw InputError(SourceLoc{cfg.source, 0, 0, "/vae/latent_dim"},
                     detail::cat("the stage networks read ", diffusion::kRelLatentDims, "-d relation latents, got ",
                                 vc.latent_dim));
  return vc;
}

// ---- RelationVaeTask -----------------------------------------------------------------

RelationVaeTask::RelationVaeTask(const relation::VaeConfig& cfg, const data::Vocab& vocab,
                                 const data::Bounds& element_bounds, Rng& rng)
    : cfg_(cfg), vocab_(vocab), spec_(relation::vae_batch_spec(cfg, vocab, element_bounds)),
      vae_(std::make_unique<relation::RelationVae>(cfg, rng)) {}

relation::VaeBatch RelationVaeTask::vae_batch(const TrainBatch& batch, bool noisy) const {
  CL_CHECK(batch.graphs.size() == batch.rooms.size() && batch.graph_slots.size() == batch.rooms.size(),
           "the relation VAE needs batches with relation graphs (TrainDataOptions::graphs)");
  CL_CHECK(!noisy || batch.noisy_graphs.size() == batch.rooms.size(),
           "the VAE's noisy term needs batches with edited graph copies (TrainData::set_noisy_graph_copies)");
  const auto& graphs = noisy ? batch.noisy_graphs : batch.graphs;
  std::vector<relation::VaeRoom> rooms(batch.rooms.size());
  for (size_t b = 0; b < rooms.size(); ++b) rooms[b] = {&batch.rooms[b], graphs[b], batch.graph_slots[b]};
  return relation::make_vae_batch(rooms, spec_);
}

relation::VaeLossTerms RelationVaeTask::vae_loss(const relation::VaeBatch& vb, Rng& rng) const {
  return relation::vae_loss(*vae_, vb, rng, training_);
}

LossTerms RelationVaeTask::loss(const TrainBatch& batch, const TaskRandom& r) {
  relation::VaeLossTerms vt = vae_loss(vae_batch(batch), r.rng);
  LossTerms lt;
  lt.total = vt.total;
  lt.terms = {{"loss_rel_ce", vt.rel_ce}, {"loss_kl", vt.kl}};
  for (relation::Category c : relation::all_categories())
    lt.metrics.emplace_back(std::string("ce_") + relation::category_name(c), vt.ce_per_category[size_t(c)]);
  return lt;
}

void RelationVaeTask::set_training(bool on) {
  training_ = on;
  vae_->train(on);
}

void RelationVaeTask::save_model(CheckpointWriter& w, const std::string& prefix) const {
  vae_->save_state(w, nn::join_name(prefix, "vae"));
}

void RelationVaeTask::load_model(const CheckpointReader& r, const std::string& prefix) {
  vae_->load_state(r, nn::join_name(prefix, "vae"));
}

nlohmann::json RelationVaeTask::header() const {
  return {{"task", "vae"}, {"vae_config", relation::vae_config_to_json(cfg_)}, {"network_prefix", "vae"}};
}

// ---- CoTrainTask --------------------------------------------------------------------

CoTrainTask::CoTrainTask(RelationVaeTask& vae, StageTask& box, double vae_weight, double box_weight,
                         CotrainLatent latent, double noisy_vae_weight)
    : vae_(vae), box_(box), w_vae_(vae_weight), w_box_(box_weight), latent_(latent), w_noisy_(noisy_vae_weight) {
  CL_CHECK(box.spec().given.has(diffusion::Field::RelLatent), "co-training needs a stage that is given relation "
           "latents; ", box.spec().name, " is not");
}

std::vector<nn::NamedParam> CoTrainTask::parameters() const {
  auto p = vae_.parameters();
  auto q = box_.parameters();
  p.insert(p.end(), q.begin(), q.end());
  return p;
}

LossTerms CoTrainTask::loss(const TrainBatch& batch, const TaskRandom& r) {
  relation::VaeBatch vb = vae_.vae_batch(batch);
  relation::VaeLossTerms vt = vae_.vae_loss(vb, r.rng);
  // docs/design/cascade.md §5 (open point 12): samples while training, the mean for validation.
  Var z = latent_ == CotrainLatent::Sample && vae_.training() ? vt.latents : vt.posterior.mu;
  Var slots = relation::latents_to_slots(z, vb, batch.nodes.N);
  LossTerms bt = box_.loss_with(batch, r, slots);
  LossTerms lt;
  Var a = w_vae_ == 1.0 ? vt.total : scale(vt.total, static_cast<float>(w_vae_));
  Var b = w_box_ == 1.0 ? bt.total : scale(bt.total, static_cast<float>(w_box_));
  lt.total = add(a, b);
  lt.terms = bt.terms;
  lt.terms.emplace_back("loss_rel_ce", vt.rel_ce);
  lt.terms.emplace_back("loss_kl", vt.kl);
  // The edited copies exist in training batches only; validation stays the paper's loss.
  if (w_noisy_ > 0 && vae_.training()) {
    relation::VaeLossTerms nt = vae_.vae_loss(vae_.vae_batch(batch, /*noisy=*/true), r.rng);
    lt.total = add(lt.total, scale(nt.total, static_cast<float>(w_noisy_)));
    lt.terms.emplace_back("loss_rel_ce_noisy", nt.rel_ce);
  }
  lt.metrics = bt.metrics;
  for (relation::Category c : relation::all_categories())
    lt.metrics.emplace_back(std::string("ce_") + relation::category_name(c), vt.ce_per_category[size_t(c)]);
  return lt;
}

void CoTrainTask::set_training(bool on) {
  vae_.set_training(on);
  box_.set_training(on);
}

void CoTrainTask::save_model(CheckpointWriter& w, const std::string& prefix) const {
  vae_.save_model(w, prefix);
  box_.save_model(w, prefix);
}

void CoTrainTask::load_model(const CheckpointReader& r, const std::string& prefix) {
  vae_.load_model(r, prefix);
  box_.load_model(r, prefix);
}

nlohmann::json CoTrainTask::header() const {
  return {{"task", "cotrain"},
          {"stage", box_.spec().name},
          {"box", box_.header()},
          {"vae", vae_.header()},
          {"weights", {{"vae", w_vae_}, {"box", w_box_}, {"noisy_vae", w_noisy_}}},
          {"latent", latent_ == CotrainLatent::Sample ? "sample" : "mean"}};
}

// ---- EncoderLatents -----------------------------------------------------------------

EncoderLatents::EncoderLatents(RelationVaeTask& vae, std::string source_checkpoint, bool standardise)
    : vae_(vae), source_(std::move(source_checkpoint)), standardise_(standardise) {
  const int L = vae.config().latent_dim;
  mean_.assign(L, 0.0);
  std_.assign(L, 1.0);
}

Tensor EncoderLatents::raw(const TrainBatch& batch, Tensor* occupied) {
  NoGradGuard ng;
  const bool was_training = vae_.training();
  vae_.set_training(false);
  relation::VaeBatch vb = vae_.vae_batch(batch);
  relation::VaePosterior post = vae_.vae().encode(vb);
  Tensor z = relation::latents_to_slots(post.mu, vb, batch.nodes.N).value();
  vae_.set_training(was_training);
  *occupied = Tensor::zeros({batch.nodes.B, batch.nodes.N});
  for (int64_t b = 0; b < vb.B; ++b)
    for (int64_t i = 0; i < vb.N; ++i) {
      int32_t s = vb.slot[b * vb.N + i];
      if (s >= 0) (*occupied)[b * batch.nodes.N + s] = 1.f;
    }
  return z;
}

void EncoderLatents::fit(const TrainData& data, int batch_size, uint64_t seed) {
  if (!standardise_) return;
  const int L = vae_.config().latent_dim;
  std::vector<double> s1(L, 0.0), s2(L, 0.0);
  int64_t n = 0;
  const size_t rooms = data.num_rooms(Split::Train);
  for (size_t start = 0, k = 0; start < rooms; start += static_cast<size_t>(batch_size), ++k) {
    std::vector<size_t> ids;
    for (size_t i = start; i < std::min(rooms, start + static_cast<size_t>(batch_size)); ++i) ids.push_back(i);
    TrainBatch tb = data.make(Split::Train, ids, seed + k);
    Tensor occ;
    Tensor z = raw(tb, &occ);
    for (int64_t s = 0; s < occ.numel(); ++s) {
      if (occ[s] == 0.f) continue;
      ++n;
      for (int l = 0; l < L; ++l) {
        const double v = z[s * L + l];
        s1[l] += v, s2[l] += v * v;
      }
    }
  }
  CL_CHECK(n > 1, "no graph nodes to standardise the latents over");
  for (int l = 0; l < L; ++l) {
    mean_[l] = s1[l] / n;
    const double var = std::max(0.0, s2[l] / n - mean_[l] * mean_[l]);
    std_[l] = std::max(std::sqrt(var), 1e-6);  // a collapsed channel stays finite
  }
  fitted_nodes_ = n;
}

Tensor EncoderLatents::latents(const TrainBatch& batch) {
  Tensor occ;
  Tensor z = raw(batch, &occ);
  const int L = vae_.config().latent_dim;
  for (int64_t s = 0; s < occ.numel(); ++s)
    for (int l = 0; l < L; ++l)
      z[s * L + l] = occ[s] != 0.f ? static_cast<float>((z[s * L + l] - mean_[l]) / std_[l]) : 0.f;
  return z;
}

nlohmann::json EncoderLatents::header() const {
  return {{"source", "posterior mean of the frozen relation VAE encoder"},
          {"vae_checkpoint", source_},
          {"standardised", standardise_},
          {"standardisation", "per channel: (mu - mean) / std over the training rooms' nodes; unoccupied slots 0"},
          {"mean", mean_},
          {"std", std_},
          {"fitted_nodes", fitted_nodes_},
          {"vae_config", relation::vae_config_to_json(vae_.config())}};
}

}  // namespace caslayout::train
