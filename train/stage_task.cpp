#include "train/stage_task.h"

#include <cmath>

#include "core/error.h"
#include "core/ops/elementwise.h"
#include "core/ops/loss.h"
#include "diffusion/sampler_config.h"
#include "train/layout_penalty.h"

namespace caslayout::train {

StageTaskOptions stage_task_options(const TrainConfig& cfg, const std::string& task) {
  StageTaskOptions o;
  o.schedule = cfg.schedule;
  o.objective = cfg.objective_for(task);
  o.time_input = cfg.time_input;
  o.recon_weight = cfg.recon_weight;
  o.size_weight = cfg.size_weight;
  o.floor_weight = cfg.floor_weight;
  o.overlap_weight = cfg.overlap_weight;
  o.wall_weight = cfg.wall_weight;
  o.geometry_alpha_power = cfg.geometry_alpha_power;
  const auto it = cfg.stages.find(task);
  if (it != cfg.stages.end()) o.geometry_phases = it->second.geometry_phases;
  return o;
}

namespace {

// The network's clean-block estimate x̂0 (B, N, W) from its output and x_t:
// ε: (x_t − σ ε̂)/α;  x0: the output;  v: α x_t − σ v̂.
Var predicted_x0(const Var& out, const StageTargets& st, const diffusion::Schedule& schedule,
                 diffusion::PredictionType prediction) {
  if (prediction == diffusion::PredictionType::X0) return out;
  const int64_t B = st.x_t.size(0), per = st.x_t.numel() / std::max<int64_t>(1, B);
  Tensor a_xt(st.x_t.shape()), coef({B, 1, 1});
  for (int64_t b = 0; b < B; ++b) {
    const diffusion::Level l = schedule.level(st.t[static_cast<size_t>(b)]);
    const bool eps = prediction == diffusion::PredictionType::Epsilon;
    const float a = static_cast<float>(eps ? 1.0 / l.alpha : l.alpha);
    coef[b] = static_cast<float>(eps ? -l.sigma / l.alpha : -l.sigma);
    for (int64_t i = 0; i < per; ++i) a_xt[b * per + i] = a * st.x_t[b * per + i];
  }
  return add(Var(a_xt), mul(Var(coef), out));
}

}  // namespace

bool StageTask::uses_layout_terms() const {
  bool any = opt_.floor_weight > 0 || opt_.overlap_weight > 0 || opt_.wall_weight > 0;
  for (const GeometryPhase& g : opt_.geometry_phases)
    any = any || g.floor_weight > 0 || g.overlap_weight > 0 || g.wall_weight > 0;
  return any && spec_.noised.has(diffusion::Field::Translation) && spec_.noised.has(diffusion::Field::Rotation);
}

const GeometryPhase* StageTask::current_phase() const {
  for (const GeometryPhase& g : opt_.geometry_phases)
    if (step_ < g.until_step) return &g;
  return nullptr;
}

std::array<double, 3> StageTask::geometry_weights() const {
  const GeometryPhase* g = current_phase();
  if (g) return {g->floor_weight, g->overlap_weight, g->wall_weight};
  return {opt_.floor_weight, opt_.overlap_weight, opt_.wall_weight};
}

diffusion::ObjectiveConfig StageTask::current_objective() const {
  diffusion::ObjectiveConfig o = opt_.objective;
  const GeometryPhase* g = current_phase();
  if (g && g->t_power) o.t_power = *g->t_power;
  return o;
}

void StageTask::add_layout_terms(const TrainBatch& batch, const StageTargets& st, const Var& out, LossTerms* lt) const {
  const int V = model_.denoiser.vocab_size;
  const int t_off = noised_offset(spec_, diffusion::Field::Translation, V);
  const int r_off = noised_offset(spec_, diffusion::Field::Rotation, V);
  std::vector<double> alpha_bar(st.t.size());
  for (size_t b = 0; b < st.t.size(); ++b) {
    const double a = schedule_.level(st.t[b]).alpha;
    alpha_bar[b] = std::pow(a * a, opt_.geometry_alpha_power);
  }
  CL_CHECK(opt_.furniture.has_value(), "stage ", spec_.name, ": the geometric losses need the furniture bounds");
  const data::LayoutPenaltyBatch pb = data::make_layout_penalty_batch(batch.nodes, *opt_.furniture, alpha_bar);
  const Var x0 = predicted_x0(out, st, schedule_, opt_.objective.prediction);
  using Penalty = Var (*)(const Var&, int, int, const data::LayoutPenaltyBatch&);
  const auto [floor_weight, overlap_weight, wall_weight] = geometry_weights();
  const struct {
    const char* name;
    double weight;
    Penalty penalty;
  } terms[3] = {{"loss_floor", floor_weight, floor_penalty},
                {"loss_overlap", overlap_weight, overlap_penalty},
                {"loss_wall", wall_weight, wall_penalty}};
  for (const auto& [name, weight, penalty] : terms) {
    if (weight <= 0) continue;
    Var v = penalty(x0, t_off, r_off, pb);
    lt->total = add(lt->total, scale(v, static_cast<float>(weight)));
    lt->terms.emplace_back(name, v);
    lt->term_counts.push_back(pb.divisor);
    lt->term_coefs.push_back(weight);
  }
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
  StageObjective obj{&schedule_, current_objective(), opt_.time_input, static_cast<float>(opt_.size_weight)};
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
  if (uses_layout_terms()) add_layout_terms(batch, st, out.eps, &lt);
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
        {"t_min", opt_.objective.t_min},
        {"t_power", opt_.objective.t_power}}},
      // docs/design/cascade.md §3 / docs/design/samplers.md §11.14: what the network was told as its time.
      {"time_input", diffusion::to_string(opt_.time_input)},
      {"losses",
       {{"recon_weight", opt_.recon_weight},
        {"size_weight", opt_.size_weight},
        {"floor_weight", opt_.floor_weight},
        {"overlap_weight", opt_.overlap_weight},
        {"wall_weight", opt_.wall_weight},
        {"geometry_alpha_power", opt_.geometry_alpha_power},
        {"geometry_phases", geometry_phases_to_json(opt_.geometry_phases)}}}};
  if (latent_source_) h["rel_latent"] = latent_source_->header();
  return h;
}

}  // namespace caslayout::train
