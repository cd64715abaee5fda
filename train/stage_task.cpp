#include "train/stage_task.h"

#include "core/error.h"
#include "core/ops/elementwise.h"
#include "core/ops/loss.h"
#include "diffusion/sampler_config.h"

namespace caslayout::train {

StageTaskOptions stage_task_options(const TrainConfig& cfg) {
  StageTaskOptions o;
  o.schedule = cfg.schedule;
  o.objective = cfg.objective;
  o.time_input = cfg.time_input;
  o.recon_weight = cfg.recon_weight;
  o.size_weight = cfg.size_weight;
  return o;
}

StageTask::StageTask(const diffusion::StageSpec& spec, const diffusion::ModelConfig& model,
                     const StageTaskOptions& opt, Rng& rng)
    : spec_(spec), model_(model), opt_(opt), schedule_(opt.schedule),
      net_(std::make_unique<diffusion::StageDenoiser>(spec, model.denoiser, rng)) {}

LossTerms StageTask::loss(const TrainBatch& batch, const TaskRandom& r) {
  Var latents;
  if (reads_latents()) {
    CL_CHECK(latent_source_ != nullptr, "stage ", spec_.name,
             " reads relation latents: give it a LatentSource (the co-trained encoder) or train it with cotrain");
    latents = Var(latent_source_->latents(batch));
  }
  return loss_with(batch, r, latents);
}

LossTerms StageTask::loss_with(const TrainBatch& batch, const TaskRandom& r, const Var& rel_latent) {
  StageObjective obj{&schedule_, opt_.objective, opt_.time_input, static_cast<float>(opt_.size_weight)};
  StageTargets st =
      make_stage_targets(spec_, batch.nodes, model_.denoiser.vocab_size, obj, rel_latent, r.noise);
  diffusion::DenoiserOutput out = net_->forward(st.input, nullptr, net_->training() ? &r.rng : nullptr);
  LossTerms lt;
  Var eps = masked_mse(out.eps, Var(st.target), st.weight, static_cast<float>(std::max<int64_t>(1, st.valid_slots)));
  Var recon;
  if (spec_.arch_obb_recon && st.arch_count > 0)
    recon = masked_mse(out.arch_obb, Var(st.arch_target), st.arch_mask, static_cast<float>(st.arch_count));
  else
    recon = Var(Tensor::zeros({1}));  // no building element in the batch (e.g. all drawn without a floor plan)
  lt.total = opt_.recon_weight == 1.0 ? add(eps, recon) : add(eps, scale(recon, static_cast<float>(opt_.recon_weight)));
  lt.terms = {{"loss_eps", eps}, {"loss_recon", recon}};
  lt.metrics = {{"valid_slots", static_cast<double>(st.valid_slots)}};
  // What each term divides by (masked_mse above), for data-parallel weighting.
  lt.term_counts = {static_cast<double>(st.valid_slots), static_cast<double>(st.arch_count)};
  lt.term_coefs = {1.0, opt_.recon_weight};
  lt.metric_additive = {true};
  return lt;
}

void StageTask::save_model(CheckpointWriter& w, const std::string& prefix) const {
  net_->save_state(w, nn::join_name(prefix, "denoiser"));
}

void StageTask::load_model(const CheckpointReader& r, const std::string& prefix) {
  net_->load_state(r, nn::join_name(prefix, "denoiser"));
}

nlohmann::json model_config_to_json(const diffusion::ModelConfig& m) {
  const auto& d = m.denoiser;
  nlohmann::json stages = nlohmann::json::array();
  for (auto s : m.stages) stages.push_back(diffusion::stage_name(s));
  return {{"format", "caslayout-model"},
          {"version", 1},
          {"room_type", m.room_type},
          {"size_name", m.size_name},
          {"vocab_size", d.vocab_size},
          {"n_max", d.n_max},
          {"d_model", d.d_model},
          {"heads", d.heads},
          {"blocks", d.blocks},
          {"ffn_hidden", d.ffn_hidden},
          {"t_dim", d.t_dim},
          {"dropout", d.dropout},
          {"encoders", {{"category", d.enc_category}, {"box", d.enc_box}, {"feat", d.enc_feat}, {"rel_latent", d.enc_rel}}},
          {"floor_plan", {{"resolution", d.floor_resolution}, {"patch", d.floor_patch}}},
          {"stages", stages}};
}

nlohmann::json StageTask::header() const {
  const auto& s = opt_.schedule;
  nlohmann::json h = {
      {"task", "stage"},
      {"stage", spec_.name},
      {"model_config", model_config_to_json(model_)},
      {"model_config_source", model_.source},
      {"network_prefix", "denoiser"},
      {"diffusion",
       {{"beta_schedule", diffusion::to_string(s.kind)},
        {"num_train_steps", s.num_train_steps},
        {"beta_start", s.beta_start},
        {"beta_end", s.beta_end},
        {"prediction", diffusion::to_string(opt_.objective.prediction)},
        {"t_min", opt_.objective.t_min}}},
      // MODEL.md §3 / SAMPLERS.md §11.14: what the network was told as its time.
      {"time_input", diffusion::to_string(opt_.time_input)},
      {"losses", {{"recon_weight", opt_.recon_weight}, {"size_weight", opt_.size_weight}}}};
  if (latent_source_) h["rel_latent"] = latent_source_->header();
  return h;
}

}  // namespace caslayout::train
