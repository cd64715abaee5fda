#include "train/latent_probe.h"

#include <cmath>

#include "core/checkpoint_io.h"
#include "core/error.h"
#include "core/train_checkpoint.h"
#include "data/json_cursor.h"
#include "data/normalize.h"
#include "diffusion/sampler_config.h"
#include "diffusion/sampler_random.h"
#include "diffusion/stage_spec.h"
#include "relation/vae_model.h"
#include "train/stage_inputs.h"
#include "train/stage_task.h"
#include "train/train_data.h"
#include "train/vae_task.h"

namespace caslayout::train {

namespace {

using diffusion::Field;

// Every training index drawn is `t`; the normals come from a seeded stream, so
// the latent modes of one batch and timestep see identical noise.
class FixedTime final : public diffusion::RandomSource {
 public:
  FixedTime(int t, uint64_t seed) : t_(t), normal_(seed) {}
  void fill_normal(double* out, size_t n) override { normal_.fill_normal(out, n); }
  void fill_normal(float* out, size_t n) override { normal_.fill_normal(out, n); }
  uint64_t uniform_index(uint64_t n) override {
    CL_CHECK(static_cast<uint64_t>(t_) < n, "probe timestep ", t_, " outside the ", n, " training indices");
    return static_cast<uint64_t>(t_);
  }

 private:
  int t_;
  diffusion::SeededRandom normal_;
};

}  // namespace

data::Normalizer checkpoint_normalizer(const CheckpointReader& r) {
  const nlohmann::json& m = r.meta();
  if (!m.contains("data") || !m["data"].contains("normalizer"))
    throw InputError(SourceLoc{r.path(), 0, 0, "meta/data/normalizer"}, "expected the trainer's data block");
  return data::normalizer_from_json(data::JsonCursor::parse(m["data"]["normalizer"].dump(), r.path()));
}

nlohmann::json LatentProbeReport::to_json() const {
  nlohmann::json rj = nlohmann::json::array();
  for (const auto& r : rows) {
    nlohmann::json e = {{"t", r.t}};
    for (size_t m = 0; m < modes.size(); ++m)
      e[modes[m]] = {{"translation", r.translation[m]}, {"rotation", r.rotation[m]}};
    rj.push_back(e);
  }
  return {{"rooms", rooms},
          {"furniture_slots", furniture_slots},
          {"posterior", {{"mean_sigma", mean_sigma}, {"mu_spread", mu_spread}, {"mu_rms", mu_rms}}},
          {"misplaced_nodes", misplaced_nodes},
          {"x0_error", rj}};
}

std::unique_ptr<TrainData> probe_data(const TrainConfig& cfg_in, const std::string& split, bool augment,
                                      const data::Normalizer& norm, TrainConfig* probe_cfg) {
  *probe_cfg = cfg_in;
  probe_cfg->augment = augment;
  probe_cfg->featcodes_path.clear();  // the box stage reads no feature codes
  TrainDataOptions dopt;
  dopt.graphs = true;
  dopt.quiet = true;
  dopt.split_train = split;
  dopt.split_val = split;
  dopt.normalizer = &norm;
  return std::make_unique<TrainData>(*probe_cfg, probe_cfg->model.denoiser.n_max, dopt, nullptr);
}

LatentProbeReport probe_latent_use(const TrainConfig& cfg_in, const std::string& checkpoint,
                                   const LatentProbeOptions& opt) {
  CheckpointReader reader(checkpoint);
  const nlohmann::json& meta = reader.meta();
  if (!meta.contains("task_header") || meta["task_header"].value("task", "") != "cotrain")
    throw InputError(SourceLoc{checkpoint, 0, 0, "meta/task_header/task"},
                     "expected the model.ckpt of a cotrain run (relation VAE + box stage)");
  const data::Normalizer norm = checkpoint_normalizer(reader);
  TrainConfig cfg;
  const std::unique_ptr<TrainData> data = probe_data(cfg_in, opt.split, opt.augment, norm, &cfg);

  Rng init(0);  // every weight is overwritten by the load
  RelationVaeTask vae(resolve_vae_config(cfg), data->vocab(), data->normalizer().elements, init);
  // The box stage predicts what it was trained to predict, whatever the config says now.
  StageTaskOptions sopt = stage_task_options(cfg, "cotrain");
  const nlohmann::json::json_pointer pred("/task_header/box/diffusion/prediction");
  if (meta.contains(pred) && meta.at(pred).is_string())
    sopt.objective.prediction = diffusion::parse_prediction_type(meta.at(pred).get<std::string>());
  StageTask box(diffusion::stage_spec_by_name("box"), cfg.model, sopt, init);
  CoTrainTask both(vae, box, 1.0, 1.0, CotrainLatent::Mean);
  both.load_model(reader, inference_weights_prefix(reader));
  both.set_training(false);
  return probe_latents(vae, box, cfg, *data, opt);
}

namespace {

// Sums over the rooms' latents (posterior σ, μ², per channel μ and μ²) and nodes.
struct LatentSums {
  double sigma = 0, mu2 = 0;
  int64_t latents = 0, nodes = 0;
  std::vector<double> ch1 = std::vector<double>(32, 0.0), ch2 = std::vector<double>(32, 0.0);
};

// Node k+1's latent at node k, within each room (a cyclic shift of its nodes); adds
// the batch to `sums` and counts the furniture nodes whose slot holds another type.
Tensor shifted_latents(const relation::VaeBatch& vb, const relation::VaePosterior& post, const data::NodeBatch& nb,
                       int V, LatentSums* sums, int64_t* misplaced) {
  const Tensor& mu = post.mu.value();
  const Tensor& lv = post.logvar.value();
  const int64_t L = mu.size(2), N = nb.N;
  Tensor shifted = Tensor::zeros(mu.shape());
  for (int64_t b = 0; b < vb.B; ++b) {
    const int n = vb.num_nodes[static_cast<size_t>(b)];
    for (int i = 0; i < n; ++i)
      for (int64_t l = 0; l < L; ++l) shifted[(b * vb.N + i) * L + l] = mu[(b * vb.N + (i + 1) % n) * L + l];
    for (int i = 0; i < n; ++i) {
      for (int64_t l = 0; l < L; ++l) {
        const double m = mu[(b * vb.N + i) * L + l];
        sums->sigma += std::exp(0.5 * lv[(b * vb.N + i) * L + l]);
        sums->mu2 += m * m;
        sums->ch1[static_cast<size_t>(l)] += m, sums->ch2[static_cast<size_t>(l)] += m * m;
        ++sums->latents;
      }
      ++sums->nodes;
      // Slot alignment: a furniture node's slot must hold that node's type.
      const int32_t slot = vb.slot[b * vb.N + i];
      if (vb.kind[b * vb.N + i] == static_cast<int32_t>(relation::NodeKind::Furniture)) {
        int node_type = -1, slot_type = nb.type_index[b * N + slot];
        for (int v = 0; v < V; ++v)
          if (vb.nodes.type_onehot[(b * vb.N + i) * V + v] > 0.5f) node_type = v;
        if (node_type != slot_type) ++*misplaced;
      }
    }
  }
  return shifted;
}

// Σ over the batch's furniture slots of the box stage's x̂0 error (translation,
// rotation) with `latents` as its relation latents, at timestep t.
void add_x0_errors(StageTask& box, const StageTaskOptions& sopt, const StageObjective& obj,
                   const data::NodeBatch& nb, int V, const Tensor& latents, int t, uint64_t seed, double* tr,
                   double* rot, int64_t* slots) {
  const diffusion::Level lvl = box.schedule().level(t);
  FixedTime noise(t, seed);
  StageTargets st = make_stage_targets(box.spec(), nb, V, obj, Var(latents), noise);
  diffusion::DenoiserOutput out = box.denoiser().forward(st.input, nullptr, nullptr);
  const Tensor& pred = out.eps.value();
  const Tensor& xt_tr = st.input.field(Field::Translation).value();
  const Tensor& xt_rot = st.input.field(Field::Rotation).value();
  const int64_t W = pred.size(2);
  CL_CHECK(W == diffusion::kTranslationDims + diffusion::kRotationDims, "box stage noises ", W, " channels");
  auto x0_hat = [&](float xt, float p) {
    switch (sopt.objective.prediction) {
      case diffusion::PredictionType::Epsilon: return (xt - lvl.sigma * p) / lvl.alpha;
      case diffusion::PredictionType::X0: return static_cast<double>(p);
      case diffusion::PredictionType::V: return lvl.alpha * xt - lvl.sigma * p;
    }
    return 0.0;
  };
  for (int64_t s = 0; s < nb.B * nb.N; ++s) {
    if (nb.furniture_mask[static_cast<size_t>(s)] <= 0.5f) continue;
    if (slots) ++*slots;
    double e2 = 0, r2 = 0;
    for (int q = 0; q < 3; ++q) {
      const double d = x0_hat(xt_tr[s * 3 + q], pred[s * W + q]) - nb.translation[static_cast<size_t>(s) * 3 + q];
      e2 += d * d;
    }
    for (int q = 0; q < 2; ++q) {
      const double d = x0_hat(xt_rot[s * 2 + q], pred[s * W + 3 + q]) - nb.rotation[static_cast<size_t>(s) * 2 + q];
      r2 += d * d;
    }
    *tr += std::sqrt(e2);
    *rot += std::sqrt(r2);
  }
}

}  // namespace

LatentProbeReport probe_latents(RelationVaeTask& vae, StageTask& box, const TrainConfig& cfg, const TrainData& data,
                                const LatentProbeOptions& opt) {
  const StageTaskOptions& sopt = box.options();
  LatentProbeReport rep;
  rep.modes = {"mean", "sample", "zero", "shuffled"};
  if (opt.mean_only) rep.modes.resize(1);
  const size_t M = rep.modes.size();
  std::vector<std::vector<double>> tr(opt.timesteps.size(), std::vector<double>(M, 0.0)),
      rot(opt.timesteps.size(), std::vector<double>(M, 0.0));
  LatentSums sums;
  size_t rooms = data.num_rooms(Split::Train);
  if (opt.max_rooms > 0) rooms = std::min(rooms, static_cast<size_t>(opt.max_rooms));
  // FixedTime hands out t as the uniform draw, so the draw must be the plain one (a
  // run with t_power 2 would otherwise be probed at t ≈ 0 and scored at t).
  const StageObjective obj{&box.schedule(), diffusion::fixed_time_objective(sopt.objective), sopt.time_input};
  const int V = cfg.model.denoiser.vocab_size;
  NoGradGuard ng;
  for (size_t start = 0, k = 0; start < rooms; start += static_cast<size_t>(opt.batch_size), ++k) {
    std::vector<size_t> ids;
    for (size_t i = start; i < std::min(rooms, start + static_cast<size_t>(opt.batch_size)); ++i) ids.push_back(i);
    TrainBatch tb = data.make(Split::Train, ids, opt.seed + k);
    const data::NodeBatch& nb = tb.nodes;
    const int64_t B = nb.B, N = nb.N, L = vae.config().latent_dim;
    relation::VaeBatch vb = vae.vae_batch(tb);
    relation::VaePosterior post = vae.vae().encode(vb);
    const Tensor& mu = post.mu.value();
    const Tensor& lv = post.logvar.value();
    // Posterior samples with a fixed seed (what co-training fed the box stage).
    Tensor sampled = mu.clone();
    {
      Rng r(opt.seed * 7919 + k);
      for (int64_t q = 0; q < sampled.numel(); ++q)
        sampled[q] += static_cast<float>(std::exp(0.5 * lv[q]) * r.normal());
    }
    const Tensor shifted = shifted_latents(vb, post, nb, V, &sums, &rep.misplaced_nodes);
    std::vector<Tensor> modes = {relation::latents_to_slots(Var(mu), vb, N).value(),
                                 relation::latents_to_slots(Var(sampled), vb, N).value(),
                                 Tensor::zeros({B, N, L}),
                                 relation::latents_to_slots(Var(shifted), vb, N).value()};
    modes.resize(M);
    for (size_t ti = 0; ti < opt.timesteps.size(); ++ti)
      for (size_t m = 0; m < M; ++m)
        add_x0_errors(box, sopt, obj, nb, V, modes[m], opt.timesteps[ti], opt.seed * 1000003 + k * 101 + ti,
                      &tr[ti][m], &rot[ti][m], m == 0 && ti == 0 ? &rep.furniture_slots : nullptr);
    rep.rooms += B;
  }
  CL_CHECK(rep.furniture_slots > 0 && sums.latents > 0, "no furniture to probe in split ", opt.split);
  for (size_t ti = 0; ti < opt.timesteps.size(); ++ti) {
    LatentProbeRow row;
    row.t = opt.timesteps[ti];
    for (size_t m = 0; m < M; ++m) {
      row.translation.push_back(tr[ti][m] / static_cast<double>(rep.furniture_slots));
      row.rotation.push_back(rot[ti][m] / static_cast<double>(rep.furniture_slots));
    }
    rep.rows.push_back(row);
  }
  rep.mean_sigma = sums.sigma / static_cast<double>(sums.latents);
  rep.mu_rms = std::sqrt(sums.mu2 / static_cast<double>(sums.latents));
  double spread = 0;
  for (size_t l = 0; l < sums.ch1.size(); ++l) {
    const double m = sums.ch1[l] / static_cast<double>(sums.nodes);
    spread += std::sqrt(std::max(0.0, sums.ch2[l] / static_cast<double>(sums.nodes) - m * m));
  }
  rep.mu_spread = spread / static_cast<double>(sums.ch1.size());
  return rep;
}

}  // namespace caslayout::train
