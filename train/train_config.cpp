#include "train/train_config.h"

#include <algorithm>

#include "core/error.h"
#include "data/json_cursor.h"
#include "data/vocab.h"
#include "diffusion/sampler_config.h"
#include "train/sample_metrics.h"

namespace caslayout::train {

using data::JsonCursor;

const std::vector<std::string>& known_task_names() {
  static const std::vector<std::string> v{"type", "property", "relation_latent", "box", "vae", "cotrain"};
  return v;
}

const std::vector<std::string>& recipe_task_names() {
  static const std::vector<std::string> v{"type", "property", "cotrain", "relation_latent"};
  return v;
}

namespace {

std::string dir_of(const std::string& path) {
  size_t p = path.find_last_of('/');
  return p == std::string::npos ? "." : path.substr(0, p);
}

std::string resolve(const std::string& base_dir, const std::string& p) {
  if (p.empty() || p[0] == '/') return p;
  return base_dir + "/" + p;
}

int64_t get_int(const JsonCursor& o, const char* key, int64_t dflt, int64_t lo) {
  if (!o.has(key)) return dflt;
  JsonCursor c = o.at(key);
  int64_t v = c.as_int();
  if (v < lo) c.fail("expected an integer >= " + std::to_string(lo) + ", got " + std::to_string(v));
  return v;
}

double get_num(const JsonCursor& o, const char* key, double dflt, double lo, double hi) {
  if (!o.has(key)) return dflt;
  JsonCursor c = o.at(key);
  double v = c.as_double();
  if (v < lo || v > hi)
    c.fail(detail::cat("expected a number in [", lo, ", ", hi, "], got ", v));
  return v;
}

bool get_bool(const JsonCursor& o, const char* key, bool dflt) { return o.has(key) ? o.at(key).as_bool() : dflt; }

void parse_data(const JsonCursor& d, const std::string& dir, TrainConfig& c) {
  d.reject_unknown_keys({"path", "config", "featcodes", "train_split", "val_split", "filter", "augment", "augmentations"});
  if (d.has("path")) c.data_path = resolve(dir, d.at("path").as_string());
  if (d.has("config")) c.data_config_path = resolve(dir, d.at("config").as_string());
  if (d.has("featcodes")) {
    const std::string f = d.at("featcodes").as_string();
    c.featcodes_path = f.empty() ? "" : resolve(dir, f);
  }
  c.train_split = d.get_string("train_split", c.train_split);
  c.val_split = d.get_string("val_split", c.val_split);
  c.filter = d.get_string("filter", c.filter);
  if (c.filter != "" && c.filter != "atiss") d.at("filter").fail("expected \"\" or \"atiss\", got \"" + c.filter + "\"");
  c.augment = get_bool(d, "augment", c.augment);
  const data::DataConfig& dc = c.data_config_path.empty() ? data::builtin_data_config(c.room_type)
                                                          : data::load_data_config(c.data_config_path);
  c.augmentations = dc.augment;
  if (d.has("augmentations")) {
    JsonCursor a = d.at("augmentations");
    a.reject_unknown_keys({"rotate_90", "permute_slots", "p_mask_elements", "p_no_floor_plan", "p_completion", "p_mirror",
                           "p_drop_furniture", "drop_furniture_rate", "p_relation_noise", "relation_noise_rate"});
    auto& g = c.augmentations;
    g.rotate_90 = get_bool(a, "rotate_90", g.rotate_90);
    g.permute_slots = get_bool(a, "permute_slots", g.permute_slots);
    g.p_mask_elements = get_num(a, "p_mask_elements", g.p_mask_elements, 0, 1);
    g.p_no_floor_plan = get_num(a, "p_no_floor_plan", g.p_no_floor_plan, 0, 1);
    g.p_completion = get_num(a, "p_completion", g.p_completion, 0, 1);
    c.p_mirror = get_num(a, "p_mirror", c.p_mirror, 0, 1);
    c.p_drop_furniture = get_num(a, "p_drop_furniture", c.p_drop_furniture, 0, 1);
    c.drop_furniture_rate = get_num(a, "drop_furniture_rate", c.drop_furniture_rate, 0, 1);
    c.p_relation_noise = get_num(a, "p_relation_noise", c.p_relation_noise, 0, 1);
    c.relation_noise_rate = get_num(a, "relation_noise_rate", c.relation_noise_rate, 0, 1);
    c.augmentations_overridden = true;
  }
}

void parse_optimizer(const JsonCursor& o, TrainConfig& c) {
  o.reject_unknown_keys({"lr", "beta1", "beta2", "eps", "weight_decay", "grad_clip", "decay"});
  c.adamw.lr = get_num(o, "lr", c.adamw.lr, 0, 10);
  c.adamw.beta1 = get_num(o, "beta1", c.adamw.beta1, 0, 0.999999);
  c.adamw.beta2 = get_num(o, "beta2", c.adamw.beta2, 0, 0.999999999);
  c.adamw.eps = get_num(o, "eps", c.adamw.eps, 0, 1);
  c.adamw.weight_decay = get_num(o, "weight_decay", c.adamw.weight_decay, 0, 1);
  c.grad_clip = get_num(o, "grad_clip", c.grad_clip, 0, 1e12);
  std::string decay = o.get_string("decay", "all");
  if (decay != "all" && decay != "matrices") o.at("decay").fail("expected \"all\" or \"matrices\", got \"" + decay + "\"");
  c.decay_matrices_only = decay == "matrices";
}

void parse_lr(const JsonCursor& o, TrainConfig& c) {
  o.reject_unknown_keys({"shape", "warmup_steps", "min_lr", "decay_per_epoch", "total_steps"});
  std::string shape = o.get_string("shape", "constant");
  auto s = nn::lr_shape_from_name(shape);
  if (!s) o.at("shape").fail("expected \"constant\", \"linear_warmup\" or \"cosine\", got \"" + shape + "\"");
  c.lr.shape = *s;
  c.lr.warmup_steps = get_int(o, "warmup_steps", 0, 0);
  c.lr.total_steps = get_int(o, "total_steps", 0, 0);
  c.lr.min_lr = get_num(o, "min_lr", 0, 0, 10);
  c.lr.decay_per_epoch = get_num(o, "decay_per_epoch", 0, 0, 0.999999);
}

void parse_diffusion(const JsonCursor& o, TrainConfig& c) {
  o.reject_unknown_keys(
      {"beta_schedule", "num_train_steps", "beta_start", "beta_end", "prediction", "time_input", "t_min", "t_power"});
  try {
    if (o.has("beta_schedule")) c.schedule.kind = diffusion::parse_beta_schedule(o.at("beta_schedule").as_string());
    if (o.has("prediction")) c.objective.prediction = diffusion::parse_prediction_type(o.at("prediction").as_string());
    if (o.has("time_input")) c.time_input = diffusion::parse_time_input(o.at("time_input").as_string());
  } catch (const InputError& e) {
    throw InputError(o.loc(), e.what());
  }
  c.schedule.num_train_steps = static_cast<int>(get_int(o, "num_train_steps", c.schedule.num_train_steps, 2));
  c.schedule.beta_start = get_num(o, "beta_start", c.schedule.beta_start, 1e-12, 0.999);
  c.schedule.beta_end = get_num(o, "beta_end", c.schedule.beta_end, 1e-12, 0.999);
  c.objective.t_min = static_cast<int>(get_int(o, "t_min", c.objective.t_min, 0));
  c.objective.t_power = get_num(o, "t_power", c.objective.t_power, 1, 100);
  if (c.objective.t_min >= c.schedule.num_train_steps)
    o.at("t_min").fail("must be below num_train_steps = " + std::to_string(c.schedule.num_train_steps));
}

void parse_losses(const JsonCursor& o, TrainConfig& c) {
  o.reject_unknown_keys({"recon_weight", "size_weight", "cotrain_vae_weight", "cotrain_box_weight", "cotrain_latent",
                         "cotrain_noisy_vae_weight", "floor_weight", "overlap_weight", "wall_weight",
                         "geometry_alpha_power"});
  c.recon_weight = get_num(o, "recon_weight", c.recon_weight, 0, 1e6);
  c.size_weight = get_num(o, "size_weight", c.size_weight, 0, 1e6);
  c.cotrain_vae_weight = get_num(o, "cotrain_vae_weight", c.cotrain_vae_weight, 0, 1e6);
  c.cotrain_box_weight = get_num(o, "cotrain_box_weight", c.cotrain_box_weight, 0, 1e6);
  c.cotrain_noisy_vae_weight = get_num(o, "cotrain_noisy_vae_weight", c.cotrain_noisy_vae_weight, 0, 1e6);
  c.floor_weight = get_num(o, "floor_weight", c.floor_weight, 0, 1e6);
  c.overlap_weight = get_num(o, "overlap_weight", c.overlap_weight, 0, 1e6);
  c.wall_weight = get_num(o, "wall_weight", c.wall_weight, 0, 1e6);
  c.geometry_alpha_power = get_num(o, "geometry_alpha_power", c.geometry_alpha_power, 0, 100);
  std::string l = o.get_string("cotrain_latent", "sample");
  if (l != "sample" && l != "mean") o.at("cotrain_latent").fail("expected \"sample\" or \"mean\", got \"" + l + "\"");
  c.cotrain_latent = l == "mean" ? CotrainLatent::Mean : CotrainLatent::Sample;
}

// cosine_restart_at: one step or a list of them (0 or [] = none), each > 0; the
// order and the range against the schedule: check_schedule_lengths.
std::vector<int64_t> get_restarts(const JsonCursor& s) {
  std::vector<int64_t> out;
  if (!s.has("cosine_restart_at")) return out;
  const JsonCursor c = s.at("cosine_restart_at");
  if (!c.is_array()) {
    const int64_t v = get_int(s, "cosine_restart_at", 0, 0);
    if (v > 0) out.push_back(v);
    return out;
  }
  for (size_t i = 0; i < c.size(); ++i) {
    const int64_t v = c.at(i).as_int();
    if (v <= 0) c.at(i).fail("expected a step > 0, got " + std::to_string(v));
    out.push_back(v);
  }
  return out;
}

// stages.<box stage>.geometry_phases: a list of {until_step, floor_weight, overlap_weight, wall_weight[, t_power]},
// until_step increasing and within the stage's steps.
std::vector<GeometryPhase> get_geometry_phases(const JsonCursor& a, int64_t steps) {
  if (!a.is_array())
    a.fail("expected a list of {\"until_step\": N, \"floor_weight\": w, \"overlap_weight\": w}, got " +
           data::json_excerpt(a.raw()));
  std::vector<GeometryPhase> out;
  for (size_t i = 0; i < a.size(); ++i) {
    JsonCursor p = a.at(i);
    if (!p.is_object()) p.fail("expected {\"until_step\": N, \"floor_weight\": w, \"overlap_weight\": w}, got " + data::json_excerpt(p.raw()));
    p.reject_unknown_keys({"until_step", "floor_weight", "overlap_weight", "wall_weight", "t_power"});
    if (!p.has("until_step")) p.fail("expected \"until_step\"");
    GeometryPhase g;
    g.until_step = get_int(p, "until_step", 0, 1);
    if (g.until_step >= steps) p.at("until_step").fail("expected a step below the stage's steps (" + std::to_string(steps) + ")");
    if (!out.empty() && g.until_step <= out.back().until_step)
      p.at("until_step").fail("expected a step above the previous phase's " + std::to_string(out.back().until_step));
    g.floor_weight = get_num(p, "floor_weight", 0.0, 0, 1e6);
    g.overlap_weight = get_num(p, "overlap_weight", 0.0, 0, 1e6);
    g.wall_weight = get_num(p, "wall_weight", 0.0, 0, 1e6);
    if (p.has("t_power")) g.t_power = get_num(p, "t_power", 1.0, 1, 100);
    out.push_back(g);
  }
  return out;
}

void parse_stages(const JsonCursor& o, TrainConfig& c) {
  const auto& names = known_task_names();
  for (const std::string& k : o.keys()) {
    if (std::find(names.begin(), names.end(), k) == names.end())
      o.at(k).fail("unknown stage \"" + k + "\" (expected type, property, relation_latent, box, vae or cotrain)");
    JsonCursor s = o.at(k);
    s.reject_unknown_keys(
        {"steps", "batch_size", "init_vae", "cosine_restart_at", "prediction", "t_power", "geometry_phases"});
    StageRun r;
    r.steps = get_int(s, "steps", 0, 1);
    if (!s.has("steps")) s.fail("expected \"steps\"");
    r.batch_size = static_cast<int>(get_int(s, "batch_size", 0, 1));
    r.cosine_restarts = get_restarts(s);
    // Its range against the schedule: check_schedule_lengths, once the lr schedule is known too.
    if (s.has("init_vae")) {
      r.init_vae = s.at("init_vae").as_string();
      if (k != "cotrain") s.at("init_vae").fail("only the cotrain stage starts from a trained VAE");
      if (r.init_vae != "" && r.init_vae != "vae")
        s.at("init_vae").fail("expected \"vae\" (start from the vae stage's weights) or \"\", got \"" + r.init_vae + "\"");
    }
    if (s.has("prediction")) {
      if (k == "vae") s.at("prediction").fail("the vae stage is not a diffusion stage: it has no prediction");
      try {
        r.prediction = diffusion::parse_prediction_type(s.at("prediction").as_string());
      } catch (const std::exception&) {
        s.at("prediction").fail("expected epsilon, x0 or v, got " + data::json_excerpt(s.at("prediction").raw()));
      }
    }
    if (s.has("t_power")) {
      if (k == "vae") s.at("t_power").fail("the vae stage is not a diffusion stage: it draws no training index");
      r.t_power = get_num(s, "t_power", 1.0, 1, 100);
    }
    if (s.has("geometry_phases")) {
      if (k != "box" && k != "cotrain") s.at("geometry_phases").fail("only the box stage (box, cotrain) has geometric losses");
      r.geometry_phases = get_geometry_phases(s.at("geometry_phases"), r.steps);
    }
    c.stages[k] = r;
  }
}

// logging.keep_best: "metric" (every task that logs it) or {"task": "metric", ...}.
void parse_keep_best(const JsonCursor& k, TrainConfig& c) {
  auto names = [] {
    std::string s;
    for (const auto& n : all_sample_metric_names()) s += (s.empty() ? "" : ", ") + n;
    return s;
  };
  if (k.is_string()) {
    const std::string m = k.as_string();
    if (m.empty()) return;
    const std::vector<std::string> tasks = tasks_logging(m);
    if (tasks.empty()) k.fail("unknown sampled metric \"" + m + "\" (expected one of " + names() + ")");
    for (const auto& t : tasks) c.keep_best[t] = m;
    return;
  }
  if (!k.is_object()) k.fail("expected a metric name or an object {\"<stage>\": \"<metric>\"}, got " + data::json_excerpt(k.raw()));
  for (const std::string& task : k.keys()) {
    const JsonCursor e = k.at(task);
    const auto& ms = sample_metrics_of(task);
    if (ms.empty()) e.fail("unknown stage \"" + task + "\" (expected type, property, relation_latent, box, vae or cotrain)");
    const std::string m = e.as_string();
    std::string of_task;
    bool found = false;
    for (const auto& info : ms) {
      of_task += (of_task.empty() ? "" : ", ") + info.name;
      found = found || info.name == m;
    }
    if (!found) e.fail("stage " + task + " logs no sampled metric \"" + m + "\" (it logs " + of_task + ")");
    c.keep_best[task] = m;
  }
}

void parse_logging(const JsonCursor& o, TrainConfig& c) {
  o.reject_unknown_keys({"val_every", "val_batches", "checkpoint_every", "keep_checkpoints", "progress_every",
                         "sample_metrics", "sample_every", "sample_rooms", "sample_steps", "sample_sampler",
                         "sample_seed", "keep_best"});
  c.sample_metrics = get_bool(o, "sample_metrics", c.sample_metrics);
  if (o.has("sample_every") && (!o.at("sample_every").raw().is_number_integer() || o.at("sample_every").as_int() < 1))
    o.at("sample_every").fail("expected a positive integer (steps between sampled validations; "
                              "\"sample_metrics\": false turns them off), got " + data::json_excerpt(o.at("sample_every").raw()));
  c.sample_every = get_int(o, "sample_every", c.sample_every, 1);
  c.sample_rooms = static_cast<int>(get_int(o, "sample_rooms", c.sample_rooms, 1));
  c.sample_steps = static_cast<int>(get_int(o, "sample_steps", c.sample_steps, 1));
  c.sample_seed = static_cast<uint64_t>(get_int(o, "sample_seed", static_cast<int64_t>(c.sample_seed), 0));
  if (o.has("sample_sampler")) {
    c.sample_sampler = o.at("sample_sampler").as_string();
    const auto known = diffusion::sampler_preset_names();
    if (std::find(known.begin(), known.end(), c.sample_sampler) == known.end()) {
      std::string list;
      for (const auto& n : known) list += (list.empty() ? "" : ", ") + n;
      o.at("sample_sampler").fail("unknown sampler \"" + c.sample_sampler + "\" (expected one of " + list + ")");
    }
  }
  if (o.has("keep_best")) parse_keep_best(o.at("keep_best"), c);
  if (!c.sample_metrics && !c.keep_best.empty())
    o.at("keep_best").fail("keep_best picks a checkpoint by its sampled score, but \"sample_metrics\" is false");
  c.val_every = get_int(o, "val_every", c.val_every, 0);
  c.val_batches = static_cast<int>(get_int(o, "val_batches", c.val_batches, 0));
  c.checkpoint_every = get_int(o, "checkpoint_every", c.checkpoint_every, 0);
  c.keep_checkpoints = static_cast<int>(get_int(o, "keep_checkpoints", c.keep_checkpoints, 1));
  c.progress_every = get_int(o, "progress_every", c.progress_every, 1);
}

}  // namespace

const StageRun& TrainConfig::stage(const std::string& task) const {
  auto it = stages.find(task);
  if (it == stages.end())
    throw InputError(SourceLoc{source, 0, 0, "/stages/" + task},
                     "the config gives no steps for stage \"" + task + "\" (add \"stages\": {\"" + task +
                         "\": {\"steps\": N}})");
  return it->second;
}

std::string TrainConfig::keep_best_for(const std::string& task) const {
  const auto it = keep_best.find(task);
  return it == keep_best.end() ? std::string() : it->second;
}

diffusion::ObjectiveConfig TrainConfig::objective_for(const std::string& task) const {
  diffusion::ObjectiveConfig o = objective;
  auto it = stages.find(task);
  if (it != stages.end() && it->second.prediction) o.prediction = *it->second.prediction;
  if (it != stages.end() && it->second.t_power) o.t_power = *it->second.t_power;
  return o;
}

int TrainConfig::batch_size_for(const std::string& task) const {
  auto it = stages.find(task);
  return it != stages.end() && it->second.batch_size > 0 ? it->second.batch_size : batch_size;
}

// The learning-rate schedule against each stage's length, so a short stage fails
// here, naming the field, rather than inside nn::LrSchedule.
static void check_schedule_lengths(const JsonCursor& root, const TrainConfig& c) {
  const bool cosine = c.lr.shape == nn::LrShape::Cosine;
  const std::string warm = std::to_string(c.lr.warmup_steps);
  if (cosine && c.lr.total_steps > 0 && c.lr.total_steps <= c.lr.warmup_steps)
    root.at("lr_schedule").at("total_steps").fail("a cosine schedule needs more steps than warmup_steps (" + warm +
                                                  "), got " + std::to_string(c.lr.total_steps));
  for (const auto& [name, run] : c.stages) {
    const JsonCursor s = root.at("stages").at(name);
    const int64_t total = cosine && c.lr.total_steps > 0 ? c.lr.total_steps : run.steps;
    if (cosine && total <= c.lr.warmup_steps)
      s.at("steps").fail("a cosine schedule needs more steps than lr_schedule.warmup_steps (" + warm + "), got " +
                         std::to_string(total));
    if (run.cosine_restarts.empty()) continue;
    const JsonCursor at = s.at("cosine_restart_at");
    if (!cosine) at.fail("a warm restart needs lr_schedule.shape \"cosine\"");
    int64_t prev = c.lr.warmup_steps;
    for (size_t i = 0; i < run.cosine_restarts.size(); ++i) {
      const int64_t r = run.cosine_restarts[i];
      if (r <= prev || r >= total)
        (at.is_array() ? at.at(i) : at)
            .fail("expected " + std::string(i == 0 ? "a step after lr_schedule.warmup_steps (" + warm + ")"
                                                   : "steps in increasing order (after " + std::to_string(prev) + ")") +
                  " and before " + std::to_string(total) + ", got " + std::to_string(r));
      prev = r;
    }
  }
}

TrainConfig load_train_config(const std::string& path) {
  JsonCursor root = JsonCursor::parse_file(path);
  root.reject_unknown_keys({"format", "version", "comment", "room_type", "model", "vae", "relations", "data", "seed",
                            "batch_size", "val_batch_size", "optimizer", "lr_schedule", "ema", "diffusion", "losses",
                            "stages", "logging"});
  if (root.get_string("format", "caslayout-train") != "caslayout-train")
    root.at("format").fail("expected \"caslayout-train\"");
  if (root.has("version") && root.at("version").as_int() != 1)
    root.at("version").fail("this build reads training config version 1");
  const std::string dir = dir_of(path);
  TrainConfig c;
  c.source = path;
  try {
    c.room_type = data::canonical_room_type(root.at("room_type").as_string());
  } catch (const InputError& e) {
    root.at("room_type").fail(e.what());
  }
  c.model_path = resolve(dir, root.at("model").as_string());
  c.model = diffusion::load_model_config(c.model_path);
  if (c.model.room_type != c.room_type)
    root.at("model").fail("the model config is for \"" + c.model.room_type + "\", this config for \"" + c.room_type +
                          "\"");
  c.vae = root.has("vae") ? root.at("vae").raw() : nlohmann::json::object();
  if (!c.vae.is_object()) root.at("vae").fail("expected an object of relation-VAE settings");
  c.relations_path = root.has("relations") ? resolve(dir, root.at("relations").as_string())
                                           : resolve(dir_of(c.model_path), "../relations/" + c.room_type + ".json");
  c.data_path = resolve(dir, "../../samples/ssr3dfront/" + c.room_type);
  if (root.has("data")) parse_data(root.at("data"), dir, c);
  else parse_data(JsonCursor::parse("{}", path), dir, c);
  c.seed = static_cast<uint64_t>(get_int(root, "seed", 1, 0));
  c.batch_size = static_cast<int>(get_int(root, "batch_size", c.batch_size, 1));
  c.val_batch_size = static_cast<int>(get_int(root, "val_batch_size", 0, 0));
  if (root.has("optimizer")) parse_optimizer(root.at("optimizer"), c);
  if (root.has("lr_schedule")) parse_lr(root.at("lr_schedule"), c);
  c.lr.base_lr = c.adamw.lr;
  if (root.has("ema")) {
    JsonCursor e = root.at("ema");
    e.reject_unknown_keys({"max_decay", "power"});
    c.ema.max_decay = get_num(e, "max_decay", c.ema.max_decay, 0, 1);
    c.ema.power = get_num(e, "power", c.ema.power, 0, 10);
  }
  if (root.has("diffusion")) parse_diffusion(root.at("diffusion"), c);
  if (root.has("losses")) parse_losses(root.at("losses"), c);
  if (root.has("stages")) parse_stages(root.at("stages"), c);
  check_schedule_lengths(root, c);
  if (root.has("logging")) parse_logging(root.at("logging"), c);
  c.resolved = train_config_to_json(c);
  return c;
}

// Over 80 lines on purpose: one assignment per config field, in the order of the config
// schema (docs/training.md), so the resolved JSON reads against the parser above.
nlohmann::json geometry_phases_to_json(const std::vector<GeometryPhase>& phases) {
  nlohmann::json a = nlohmann::json::array();
  for (const GeometryPhase& g : phases) {
    a.push_back({{"until_step", g.until_step},
                 {"floor_weight", g.floor_weight},
                 {"overlap_weight", g.overlap_weight},
                 {"wall_weight", g.wall_weight}});
    if (g.t_power) a.back()["t_power"] = *g.t_power;
  }
  return a;
}

nlohmann::json train_config_to_json(const TrainConfig& c) {
  using nlohmann::json;
  json stages = json::object();
  for (const auto& [k, s] : c.stages) {
    stages[k] = {{"steps", s.steps}, {"batch_size", s.batch_size}};
    if (!s.init_vae.empty()) stages[k]["init_vae"] = s.init_vae;
    if (s.prediction) stages[k]["prediction"] = diffusion::to_string(*s.prediction);
    if (s.t_power) stages[k]["t_power"] = *s.t_power;
    if (s.cosine_restarts.size() == 1) stages[k]["cosine_restart_at"] = s.cosine_restarts.front();
    if (s.cosine_restarts.size() > 1) stages[k]["cosine_restart_at"] = s.cosine_restarts;
    if (!s.geometry_phases.empty()) stages[k]["geometry_phases"] = geometry_phases_to_json(s.geometry_phases);
  }
  const auto& g = c.augmentations;
  return json{
      {"format", "caslayout-train"},
      {"version", 1},
      {"source", c.source},
      {"room_type", c.room_type},
      {"model", c.model_path},
      {"vae", c.vae},
      {"relations", c.relations_path},
      {"data",
       {{"path", c.data_path},
        {"config", c.data_config_path},
        {"featcodes", c.featcodes_path},
        {"train_split", c.train_split},
        {"val_split", c.val_split},
        {"filter", c.filter},
        {"augment", c.augment},
        {"augmentations",
         {{"rotate_90", g.rotate_90},
          {"permute_slots", g.permute_slots},
          {"p_mask_elements", g.p_mask_elements},
          {"p_no_floor_plan", g.p_no_floor_plan},
          {"p_completion", g.p_completion},
          {"p_mirror", c.p_mirror},
          {"p_drop_furniture", c.p_drop_furniture},
          {"drop_furniture_rate", c.drop_furniture_rate},
          {"p_relation_noise", c.p_relation_noise},
          {"relation_noise_rate", c.relation_noise_rate}}}}},
      {"seed", c.seed},
      {"batch_size", c.batch_size},
      {"val_batch_size", c.val_batch_size},
      {"optimizer",
       {{"lr", c.adamw.lr},
        {"beta1", c.adamw.beta1},
        {"beta2", c.adamw.beta2},
        {"eps", c.adamw.eps},
        {"weight_decay", c.adamw.weight_decay},
        {"grad_clip", c.grad_clip},
        {"decay", c.decay_matrices_only ? "matrices" : "all"}}},
      {"lr_schedule",
       {{"shape", nn::lr_shape_name(c.lr.shape)},
        {"warmup_steps", c.lr.warmup_steps},
        {"total_steps", c.lr.total_steps},
        {"min_lr", c.lr.min_lr},
        {"decay_per_epoch", c.lr.decay_per_epoch}}},
      {"ema", {{"max_decay", c.ema.max_decay}, {"power", c.ema.power}}},
      {"diffusion",
       {{"beta_schedule", diffusion::to_string(c.schedule.kind)},
        {"num_train_steps", c.schedule.num_train_steps},
        {"beta_start", c.schedule.beta_start},
        {"beta_end", c.schedule.beta_end},
        {"prediction", diffusion::to_string(c.objective.prediction)},
        {"time_input", diffusion::to_string(c.time_input)},
        {"t_min", c.objective.t_min},
        {"t_power", c.objective.t_power}}},
      {"losses",
       {{"recon_weight", c.recon_weight},
        {"size_weight", c.size_weight},
        {"cotrain_vae_weight", c.cotrain_vae_weight},
        {"cotrain_box_weight", c.cotrain_box_weight},
        {"cotrain_noisy_vae_weight", c.cotrain_noisy_vae_weight},
        {"floor_weight", c.floor_weight},
        {"overlap_weight", c.overlap_weight},
        {"wall_weight", c.wall_weight},
        {"geometry_alpha_power", c.geometry_alpha_power},
        {"cotrain_latent", c.cotrain_latent == CotrainLatent::Mean ? "mean" : "sample"}}},
      {"stages", stages},
      {"logging",
       {{"val_every", c.val_every},
        {"val_batches", c.val_batches},
        {"checkpoint_every", c.checkpoint_every},
        {"keep_checkpoints", c.keep_checkpoints},
        {"progress_every", c.progress_every},
        {"sample_metrics", c.sample_metrics},
        {"sample_every", c.sample_every},
        {"sample_rooms", c.sample_rooms},
        {"sample_steps", c.sample_steps},
        {"sample_sampler", c.sample_sampler},
        {"sample_seed", c.sample_seed},
        {"keep_best", c.keep_best}}}};
}

}  // namespace caslayout::train
