#include "train/recipe.h"

#include <algorithm>
#include <filesystem>
#include <memory>

#include "core/error.h"
#include "core/timer.h"
#include "core/train_checkpoint.h"
#include "data/normalize.h"
#include "diffusion/stage_spec.h"
#include "train/seeds.h"
#include "train/stage_task.h"
#include "train/vae_task.h"

namespace caslayout::train {

namespace fs = std::filesystem;

std::vector<std::string> expand_stage_argument(const std::string& stage) {
  if (stage == "all") return recipe_task_names();
  const auto& names = known_task_names();
  if (std::find(names.begin(), names.end(), stage) != names.end()) return {stage};
  throw InputError(SourceLoc{"", 0, 0, "--stage"},
                   "unknown stage \"" + stage + "\" (expected all, type, property, cotrain, relation_latent, box or vae)");
}

std::vector<std::string> expand_stage_argument(const std::string& stage, const TrainConfig& cfg) {
  std::vector<std::string> tasks = expand_stage_argument(stage);
  const auto it = cfg.stages.find("cotrain");
  const bool warm = it != cfg.stages.end() && it->second.init_vae == "vae";
  if (stage == "all" && warm) {
    const auto at = std::find(tasks.begin(), tasks.end(), "cotrain");
    if (at != tasks.end()) tasks.insert(at, "vae");
  }
  return tasks;
}

nlohmann::json data_header(const TrainData& data, const TrainConfig& cfg) {
  const data::Vocab& v = data.vocab();
  nlohmann::json node_types = nlohmann::json::array();
  for (int t = 0; t < v.num_node_types(); ++t) node_types.push_back(v.node_type_name(t));
  const auto& s = data.spec();
  return {{"normalizer", data::normalizer_to_json(data.normalizer())},
          {"vocab", {{"room_type", v.room_type}, {"source", v.source}, {"classes", v.classes}, {"node_types", node_types}}},
          {"slots", {{"n_max", s.n_max()}, {"max_furniture", s.max_furniture}, {"m_max", s.m_max}}},
          {"mask", {{"extent", s.mask_extent}, {"size", s.mask_size}, {"render_size", s.render_size}}},
          {"data_path", cfg.data_path},
          {"rooms", {{"train", data.num_rooms(Split::Train)}, {"val", data.num_rooms(Split::Val)}}},
          {"augment", cfg.augment},
          {"feature_codes", s.feat_codes.empty() ? "none (feat carries no loss)" : "per jid"}};
}

namespace {

bool needs_graphs(const std::string& task) { return task != "type" && task != "property"; }

uint64_t task_id(const std::string& task) {
  const auto& n = known_task_names();
  return static_cast<uint64_t>(std::find(n.begin(), n.end(), task) - n.begin());
}

// The EMA weights of the VAE whose latents `task` reads: relation_latent those of
// cotrain (the recipe), else of vae (the no-co-training ablation); box, the
// ablation's S4, only those of vae.
std::string vae_weights(const std::string& out_dir, const std::string& task, std::string* which) {
  const std::vector<std::string> from =
      task == "box" ? std::vector<std::string>{"vae"} : std::vector<std::string>{"cotrain", "vae"};
  std::string tried;
  for (const auto& t : from) {
    std::string p = out_dir + "/" + t + "/model.ckpt";
    if (fs::exists(p)) {
      *which = t;
      return p;
    }
    tried += (tried.empty() ? "" : ", ") + p;
  }
  throw InputError(SourceLoc{out_dir, 0, 0, "--stage"},
                   "stage " + task + " reads the latents of a trained relation VAE and found no weights (" + tried +
                       "): run --stage " + from.front() + " first");
}

}  // namespace

namespace {

// The task of one recipe stage and what it owns: the stage network, the VAE (its
// own stage, co-trained, or frozen as the latent source of S3/S4), the co-training pair.
struct RecipeTask {
  std::unique_ptr<StageTask> stage;
  std::unique_ptr<RelationVaeTask> vae, frozen_vae;
  std::unique_ptr<CoTrainTask> cotrain;
  std::unique_ptr<EncoderLatents> latents;
  TrainTask* task = nullptr;
};

// cotrain warm-starts its VAE from the vae stage's weights; a --resume then
// overwrites them with cotrain's own checkpoint.
void warm_start_vae(const TrainConfig& cfg, const RecipeOptions& opt, RelationVaeTask& vae) {
  const std::string path = opt.out_dir + "/vae/model.ckpt";
  if (!fs::exists(path))
    throw InputError(SourceLoc{cfg.source, 0, 0, "/stages/cotrain/init_vae"},
                     "cotrain starts from the vae stage's weights, but " + path +
                         " does not exist: run --stage vae first (or --stage all)");
  vae.load_model(CheckpointReader(path), "model");
  if (opt.progress) *opt.progress << "[cotrain] relation VAE initialised from " << path << "\n";
}

// A stage that reads relation latents gets them from the trained VAE, frozen.
void attach_frozen_latents(const TrainConfig& cfg, const RecipeOptions& opt, const std::string& name,
                           const TrainData& data, RecipeTask* t) {
  std::string which;
  const std::string path = vae_weights(opt.out_dir, name, &which);
  Rng unused(0);
  t->frozen_vae = std::make_unique<RelationVaeTask>(resolve_vae_config(cfg), data.vocab(), data.normalizer().elements, unused);
  // A step checkpoint linked in as <out>/cotrain/model.ckpt (to try S3 on a VAE mid-run) gives its EMA weights.
  const CheckpointReader reader(path);
  t->frozen_vae->load_model(reader, inference_weights_prefix(reader));
  t->frozen_vae->set_training(false);
  // S3 targets are standardised latents (docs/design/cascade.md §4); the box stage alone reads raw means.
  const bool standardise = t->stage->spec().noised.has(diffusion::Field::RelLatent);
  t->latents = std::make_unique<EncoderLatents>(*t->frozen_vae, path, standardise);
  t->latents->fit(data, cfg.batch_size_for(name), derive_seed(cfg.seed, SeedStream::Init, 100 + task_id(name)));
  t->stage->set_latent_source(t->latents.get());
  if (opt.progress) *opt.progress << "[" << name << "] relation latents from " << path << " (" << which << ")\n";
}

RecipeTask make_recipe_task(const TrainConfig& cfg, const RecipeOptions& opt, const std::string& name,
                            const TrainData& data) {
  const StageRun& run = cfg.stage(name);
  Rng init(derive_seed(cfg.seed, SeedStream::Init, task_id(name)));
  RecipeTask t;
  if (name == "vae" || name == "cotrain") {
    t.vae = std::make_unique<RelationVaeTask>(resolve_vae_config(cfg), data.vocab(), data.normalizer().elements, init);
    t.task = t.vae.get();
  }
  if (name != "vae") {
    StageTaskOptions so = stage_task_options(cfg, name);
    so.furniture = data.normalizer().furniture;
    t.stage = std::make_unique<StageTask>(diffusion::stage_spec_by_name(name == "cotrain" ? "box" : name), cfg.model,
                                          so, init);
    t.task = t.stage.get();
  }
  if (name == "cotrain" && run.init_vae == "vae") warm_start_vae(cfg, opt, *t.vae);
  if (name == "cotrain") {
    t.cotrain = std::make_unique<CoTrainTask>(*t.vae, *t.stage, cfg.cotrain_vae_weight, cfg.cotrain_box_weight,
                                              cfg.cotrain_latent, cfg.cotrain_noisy_vae_weight);
    t.task = t.cotrain.get();
  } else if (t.stage && t.stage->reads_latents()) {
    attach_frozen_latents(cfg, opt, name, data, &t);
  }
  return t;
}

RunOptions recipe_run_options(const TrainConfig& cfg, const RecipeOptions& opt, const std::string& name,
                              const nlohmann::json& dheader) {
  const StageRun& run = cfg.stage(name);
  RunOptions ro;
  ro.dir = opt.out_dir + "/" + name;
  ro.steps = run.steps;
  ro.cosine_restarts = run.cosine_restarts;
  ro.batch_size = cfg.batch_size_for(name);
  ro.resume = opt.resume;
  ro.overfit_one_batch = opt.overfit_one_batch;
  ro.deadline = opt.deadline;
  ro.stop = opt.stop;
  ro.progress = opt.progress;
  ro.progress_tty = opt.progress_tty;
  ro.header = dheader;
  return ro;
}

}  // namespace

std::vector<TaskSummary> run_recipe(const TrainConfig& cfg, const RecipeOptions& opt) {
  std::vector<TaskSummary> out;
  bool graphs = false;
  for (const auto& t : opt.tasks) graphs = graphs || needs_graphs(t);
  TrainDataOptions dopt;
  dopt.graphs = graphs;
  TrainData data(cfg, cfg.model.denoiser.n_max, dopt, opt.progress);
  if (opt.progress && data.spec().feat_codes.empty() &&
      std::find(opt.tasks.begin(), opt.tasks.end(), "property") != opt.tasks.end())
    *opt.progress << "note: no feature codes in the data: the property stage learns sizes only (feat carries no loss)\n";
  const nlohmann::json dheader = data_header(data, cfg);

  for (const std::string& name : opt.tasks) {
    Stopwatch wall;
    RecipeTask rt = make_recipe_task(cfg, opt, name, data);
    RunOptions ro = recipe_run_options(cfg, opt, name, dheader);
    std::unique_ptr<SampledValidator> sampler;
    if (cfg.sample_metrics && opt.make_sampler && !opt.overfit_one_batch) sampler = opt.make_sampler(name, data, opt.out_dir);
    ro.sampler = sampler.get();
    if (sampler) ro.keep_best = cfg.keep_best_for(name);
    data.set_mirror(needs_graphs(name));  // cfg.p_mirror: relation stages only (train_data.h)
    data.set_vae_augmentations(name == "vae");  // furniture drop, relation noise: the VAE alone (train_data.h)
    data.set_noisy_graph_copies(name == "cotrain" && cfg.cotrain_noisy_vae_weight > 0);
    TaskSummary sum;
    sum.task = name;
    for (const auto& p : rt.task->parameters()) sum.parameters += p.second.numel();
    if (opt.progress)
      *opt.progress << "[" << name << "] " << sum.parameters << " parameters, " << ro.steps << " steps, batch "
                    << ro.batch_size << " -> " << ro.dir << "\n";
    Trainer trainer(*rt.task, data, cfg, ro);
    sum.result = trainer.run();
    sum.wall_seconds = wall.seconds();
    out.push_back(sum);
    if (sum.result.status != RunStatus::Completed) break;
  }
  return out;
}

}  // namespace caslayout::train
