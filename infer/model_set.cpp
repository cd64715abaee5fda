#include "infer/model_set.h"

#include <algorithm>
#include <filesystem>

#include "core/checkpoint_io.h"
#include "core/error.h"
#include "core/rng.h"
#include "core/train_checkpoint.h"
#include "core/var.h"
#include "data/json_cursor.h"
#include "relation/vae_config.h"

namespace caslayout::infer {

namespace fs = std::filesystem;
using diffusion::StageId;
using nlohmann::json;

namespace {

[[noreturn]] void fail(const std::string& file, const std::string& field, const std::string& what) {
  throw InputError(SourceLoc{file, 0, 0, field}, what);
}

const json& require(const json& obj, const std::string& key, const std::string& file, const std::string& ptr) {
  if (!obj.is_object() || !obj.contains(key)) fail(file, ptr + "/" + key, "missing in the checkpoint header");
  return obj.at(key);
}

diffusion::ModelConfig model_config_from_header(const json& j, const std::string& ckpt, const std::string& ptr) {
  try {
    return diffusion::model_config_from_json(j, ckpt + " " + ptr);
  } catch (const InputError& e) {
    fail(ckpt, ptr, std::string("bad model config: ") + e.what());
  }
}

// A string field of the header; a missing one or one of another type is bad input.
std::string string_at(const json& obj, const std::string& key, const std::string& file, const std::string& ptr) {
  const json& v = require(obj, key, file, ptr);
  if (!v.is_string())
    fail(file, ptr + "/" + key, std::string("expected a string, found ") + v.type_name() + " " + data::json_excerpt(v));
  return v.get<std::string>();
}

// An optional string field: `dflt` when absent, bad input when of another type.
std::string string_or(const json& obj, const std::string& key, const std::string& dflt, const std::string& file,
                      const std::string& ptr) {
  if (!obj.is_object() || !obj.contains(key)) return dflt;
  return string_at(obj, key, file, ptr);
}

// The tensor prefix of the network a task header describes: the file's inference weights
// ("model", or "ema" in a full training checkpoint) and the header's network_prefix.
std::string network_tensors(const CheckpointReader& r, const json& th, const std::string& dflt, const std::string& file,
                            const std::string& ptr) {
  return inference_weights_prefix(r) + "." + string_or(th, "network_prefix", dflt, file, ptr);
}

diffusion::ScheduleConfig schedule_from_header(const json& d, const std::string& file, const std::string& ptr) {
  diffusion::ScheduleConfig sc;
  try {
    sc.kind = diffusion::parse_beta_schedule(require(d, "beta_schedule", file, ptr).get<std::string>());
    sc.num_train_steps = require(d, "num_train_steps", file, ptr).get<int>();
    sc.beta_start = require(d, "beta_start", file, ptr).get<double>();
    sc.beta_end = require(d, "beta_end", file, ptr).get<double>();
  } catch (const json::exception& e) {
    fail(file, ptr, std::string("malformed diffusion block: ") + e.what());
  }
  if (sc.num_train_steps <= 0) fail(file, ptr + "/num_train_steps", "expected a positive count");
  return sc;
}

std::unique_ptr<StageModel> build_stage(const CheckpointReader& r, const json& th, const std::string& ptr,
                                        StageId expected, const std::string& prefix) {
  const std::string& file = r.path();
  auto sm = std::make_unique<StageModel>();
  sm->path = file;
  const std::string stage = string_at(th, "stage", file, ptr);
  if (stage != diffusion::stage_name(expected))
    fail(file, ptr + "/stage",
         "expected a checkpoint of stage \"" + std::string(diffusion::stage_name(expected)) + "\", found \"" + stage +
             "\"");
  sm->spec = &diffusion::stage_spec(expected);
  sm->model = model_config_from_header(require(th, "model_config", file, ptr), file, ptr + "/model_config");
  const json& diff = require(th, "diffusion", file, ptr);
  sm->schedule = std::make_unique<diffusion::Schedule>(schedule_from_header(diff, file, ptr + "/diffusion"));
  if (diff.contains("prediction"))
    sm->prediction = diffusion::parse_prediction_type(string_at(diff, "prediction", file, ptr + "/diffusion"));
  if (th.contains("time_input")) sm->time_input = diffusion::parse_time_input(string_at(th, "time_input", file, ptr));
  Rng rng(0);  // initial values are overwritten by the checkpoint
  sm->net = std::make_unique<diffusion::StageDenoiser>(*sm->spec, sm->model.denoiser, rng);
  sm->net->load_state(r, prefix);
  sm->net->eval();
  sm->net->set_requires_grad(false);
  return sm;
}

std::unique_ptr<relation::RelationVae> build_vae(const CheckpointReader& r, const json& vh, const std::string& ptr,
                                                 const std::string& prefix) {
  const json& vc = require(vh, "vae_config", r.path(), ptr);
  relation::VaeConfig cfg = relation::vae_config_from_json(vc, r.path() + " " + ptr + "/vae_config");
  Rng rng(0);
  auto vae = std::make_unique<relation::RelationVae>(cfg, rng);
  vae->load_state(r, prefix);
  vae->eval();
  vae->set_requires_grad(false);
  return vae;
}

std::string task_of(const CheckpointReader& r) {
  const json& m = r.meta();
  const bool tagged = m.is_object() && m.contains("format") && m.at("format").is_string() &&
                      m.at("format").get<std::string>() == kTrainCheckpointFormat;
  if (!tagged)
    fail(r.path(), "/format",
         std::string("not a caslayout training checkpoint (expected format \"") + kTrainCheckpointFormat + "\")");
  const std::string task = string_at(m, "task", r.path(), "");
  if (!m.contains("task_header") || !m.at("task_header").is_object())
    fail(r.path(), "/task_header", "missing in the checkpoint header");
  return task;
}

void expect_task(const CheckpointReader& r, const std::string& want) {
  const std::string t = task_of(r);
  if (t != want)
    fail(r.path(), "/task",
         "expected a checkpoint of task \"" + want + "\", found \"" + t + "\" (was the file moved between folders?)");
}

}  // namespace

void ModelSet::adopt_data_header(const json& meta, const std::string& path) {
  const json& d = require(meta, "data", path, "");
  json ref = {{"vocab", require(d, "vocab", path, "/data")},
              {"slots", require(d, "slots", path, "/data")},
              {"normalizer", require(d, "normalizer", path, "/data")}};
  if (have_data_) {
    for (const char* key : {"vocab", "slots", "normalizer"}) {
      if (ref.at(key) != data_ref_.at(key)) {
        std::string what = std::string(key) == "vocab" ? "vocabulary / room type" : key;
        fail(path, std::string("/data/") + key,
             "differs from " + data_ref_path_ + " (" + what + "): all files of a model set must come from one run");
      }
    }
    return;
  }
  have_data_ = true;
  data_ref_ = ref;
  data_ref_path_ = path;
  try {
    const json& v = ref.at("vocab");
    vocab_.room_type = v.at("room_type").get<std::string>();
    vocab_.classes = v.at("classes").get<std::vector<std::string>>();
    vocab_.source = path + " /data/vocab";
    // The built-in vocabulary gives the 3D-FUTURE category map when the classes agree.
    try {
      const data::Vocab& b = data::builtin_vocab(vocab_.room_type);
      if (b.classes == vocab_.classes) vocab_.category_map = b.category_map;
    } catch (const InputError&) {
    }
    const json& s = ref.at("slots");
    n_max_ = s.at("n_max").get<int>();
    max_furniture_ = s.at("max_furniture").get<int>();
    m_max_ = s.at("m_max").get<int>();
    if (d.contains("mask")) {
      const json& m = d.at("mask");
      mask_size_ = m.value("size", mask_size_);
      render_size_ = m.value("render_size", render_size_);
      mask_extent_ = m.value("extent", mask_extent_);
    }
  } catch (const json::exception& e) {
    fail(path, "/data", std::string("malformed data header: ") + e.what());
  }
  if (n_max_ <= 0 || max_furniture_ <= 0 || m_max_ < 0 || max_furniture_ + m_max_ != n_max_)
    fail(path, "/data/slots", "inconsistent slot layout (n_max must be max_furniture + m_max)");
  norm_ = data::normalizer_from_json(data::JsonCursor::parse(ref.at("normalizer").dump(), path + " /data/normalizer"));
}

namespace {

std::string model_path(const std::string& dir, const std::string& sub) {
  return (fs::path(dir) / sub / "model.ckpt").string();
}

[[noreturn]] void missing(const std::string& p, const std::string& what) {
  throw InputError(SourceLoc{p, 0, 0, ""}, "missing model file (" + what + "); train it with `caslayout train`");
}

}  // namespace

void ModelSet::check_stage_model(const StageModel& sm) const {
  if (sm.model.denoiser.vocab_size != vocab_.num_node_types())
    fail(sm.path, "/task_header/model_config/vocab_size",
         "the network has " + std::to_string(sm.model.denoiser.vocab_size) + " node types, the vocabulary " +
             std::to_string(vocab_.num_node_types()));
  if (sm.model.denoiser.n_max != n_max_)
    fail(sm.path, "/task_header/model_config/n_max",
         "the network has " + std::to_string(sm.model.denoiser.n_max) + " slots, the data header " +
             std::to_string(n_max_));
  if (sm.model.room_type != vocab_.room_type)
    fail(sm.path, "/task_header/model_config/room_type",
         "room type \"" + sm.model.room_type + "\", the other files \"" + vocab_.room_type + "\"");
}

void ModelSet::read_latent_stats(const json& th, const std::string& p) {
  const json& rl = require(th, "rel_latent", p, "/task_header");
  try {
    latent_stats_.mean = rl.at("mean").get<std::vector<double>>();
    latent_stats_.std = rl.at("std").get<std::vector<double>>();
    if (rl.contains("standardised") && !rl.at("standardised").get<bool>()) {
      latent_stats_.mean.assign(latent_stats_.mean.size(), 0.0);
      latent_stats_.std.assign(latent_stats_.std.size(), 1.0);
    }
  } catch (const json::exception& e) {
    fail(p, "/task_header/rel_latent", std::string("malformed latent statistics: ") + e.what());
  }
  if (latent_stats_.mean.size() != static_cast<size_t>(diffusion::kRelLatentDims) ||
      latent_stats_.std.size() != static_cast<size_t>(diffusion::kRelLatentDims))
    fail(p, "/task_header/rel_latent", "expected " + std::to_string(diffusion::kRelLatentDims) +
                                           " means and standard deviations");
  for (double s : latent_stats_.std)
    if (!(s > 0)) fail(p, "/task_header/rel_latent/std", "expected positive standard deviations");
}

// One of S1-S3 from its own file.
void ModelSet::load_stage_file(StageId id, const std::string& p) {
  const std::string name = diffusion::stage_name(id);
  CheckpointReader r(p);
  expect_task(r, name);
  adopt_data_header(r.meta(), p);
  const json& th = r.meta().at("task_header");
  auto sm = build_stage(r, th, "/task_header", id, network_tensors(r, th, "denoiser", p, "/task_header"));
  if (id == StageId::Property) {
    const json& d = r.meta().at("data");
    const std::string fc = string_or(d, "feature_codes", "none", p, "/data");
    sm->feat_trained = fc.rfind("none", 0) != 0;
  }
  if (id == StageId::RelationLatent) read_latent_stats(th, p);
  check_stage_model(*sm);
  stages_[static_cast<size_t>(id)] = std::move(sm);
}

// S4 and the VAE: co-trained (cotrain/), or the ablation pair box/ + vae/.
void ModelSet::load_box_and_vae(const std::string& dir, bool want_box, bool want_vae) {
  const size_t box = static_cast<size_t>(StageId::Box);
  const std::string cot = model_path(dir, "cotrain"), boxp = model_path(dir, "box"), vaep = model_path(dir, "vae");
  expected_paths_[box] = cot;
  if (fs::exists(cot)) {
    CheckpointReader r(cot);
    expect_task(r, "cotrain");
    adopt_data_header(r.meta(), cot);
    const json& th = r.meta().at("task_header");
    const json& bh = require(th, "box", cot, "/task_header");
    auto sm = build_stage(r, bh, "/task_header/box", StageId::Box,
                          network_tensors(r, bh, "denoiser", cot, "/task_header/box"));
    check_stage_model(*sm);
    stages_[box] = std::move(sm);
    const json& vh = require(th, "vae", cot, "/task_header");
    vae_ = build_vae(r, vh, "/task_header/vae", network_tensors(r, vh, "vae", cot, "/task_header/vae"));
    vae_path_ = cot;
  } else {
    if (fs::exists(boxp)) {
      CheckpointReader r(boxp);
      expect_task(r, "box");
      adopt_data_header(r.meta(), boxp);
      const json& th = r.meta().at("task_header");
      auto sm = build_stage(r, th, "/task_header", StageId::Box,
                            network_tensors(r, th, "denoiser", boxp, "/task_header"));
      check_stage_model(*sm);
      stages_[box] = std::move(sm);
      expected_paths_[box] = boxp;
    } else if (want_box) {
      missing(cot, "the co-trained box stage and relation VAE");
    }
    if (fs::exists(vaep)) {
      CheckpointReader r(vaep);
      expect_task(r, "vae");
      adopt_data_header(r.meta(), vaep);
      const json& th = r.meta().at("task_header");
      vae_ = build_vae(r, th, "/task_header", network_tensors(r, th, "vae", vaep, "/task_header"));
      vae_path_ = vaep;
    }
  }
  if (want_vae && !vae_) missing(cot, "the relation VAE (co-trained with the box stage)");
}

// The files agree with each other: the VAE's slots and types, some file at all, S3's statistics for S4.
void ModelSet::check_set(const std::string& dir) const {
  if (vae_) {
    const relation::VaeConfig& vc = vae_->config();
    if (vc.vocab_size != vocab_.num_node_types() || vc.n_max != n_max_)
      fail(vae_path_, "/task_header/vae/vae_config",
           "the relation VAE has " + std::to_string(vc.vocab_size) + " node types and " + std::to_string(vc.n_max) +
               " slots, the stage networks " + std::to_string(vocab_.num_node_types()) + " and " +
               std::to_string(n_max_));
  }
  if (!have_data_)
    throw InputError(SourceLoc{dir, 0, 0, ""}, "no model files found (expected " + model_path(dir, "type") + ", " +
                                                   model_path(dir, "cotrain") + ", ...)");
  if (has(StageId::Box) && has(StageId::RelationLatent) && latent_stats_.mean.empty())
    fail(stage(StageId::RelationLatent).path, "/task_header/rel_latent", "missing latent statistics");
}

std::unique_ptr<ModelSet> ModelSet::load(const std::string& dir, const LoadModelsOptions& opt) {
  std::unique_ptr<ModelSet> ms(new ModelSet());
  ms->dir_ = dir;
  if (!fs::is_directory(dir))
    throw InputError(SourceLoc{dir, 0, 0, ""},
                     "not a model directory (expected the output folder of `caslayout train`, holding "
                     "type/, property/, cotrain/, relation_latent/)");
  auto required = [&](StageId id) {
    return std::find(opt.required.begin(), opt.required.end(), id) != opt.required.end();
  };
  for (StageId id : {StageId::Type, StageId::Property, StageId::RelationLatent}) {
    const std::string name = diffusion::stage_name(id);
    const std::string p = model_path(dir, name);
    ms->expected_paths_[static_cast<size_t>(id)] = p;
    if (fs::exists(p))
      ms->load_stage_file(id, p);
    else if (required(id))
      missing(p, "stage " + name);
  }
  ms->load_box_and_vae(dir, required(StageId::Box), opt.require_vae);
  ms->check_set(dir);
  return ms;
}

const StageModel& ModelSet::stage(StageId id) const {
  const auto& s = stages_[static_cast<size_t>(id)];
  if (!s) {
    std::string p = expected_paths_[static_cast<size_t>(id)];
    if (p.empty()) p = (fs::path(dir_) / diffusion::stage_name(id) / "model.ckpt").string();
    throw InputError(SourceLoc{p, 0, 0, ""}, std::string("missing model file (stage ") + diffusion::stage_name(id) +
                                                 "); train it with `caslayout train`");
  }
  return *s;
}

relation::RelationVae& ModelSet::vae() const {
  if (!vae_)
    throw InputError(SourceLoc{(fs::path(dir_) / "cotrain" / "model.ckpt").string(), 0, 0, ""},
                     "missing model file (the relation VAE); train it with `caslayout train`");
  return *vae_;
}

std::vector<std::string> ModelSet::describe() const {
  std::vector<std::string> out;
  for (StageId id : diffusion::all_stages()) {
    const auto& s = stages_[static_cast<size_t>(id)];
    if (s)
      out.push_back(std::string(diffusion::stage_name(id)) + ": " + s->path + " (" +
                    std::to_string(s->net->num_parameters()) + " parameters, d " +
                    std::to_string(s->model.denoiser.d_model) + ")");
  }
  if (vae_) out.push_back("relation VAE: " + vae_path_ + " (" + std::to_string(vae_->num_parameters()) + " parameters)");
  return out;
}

}  // namespace caslayout::infer
