#include "monitor/sampled_validators.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>

#include "core/checkpoint_io.h"
#include "core/error.h"
#include "core/train_checkpoint.h"
#include "diffusion/sampler_config.h"
#include "diffusion/stage_spec.h"
#include "eval/metric_bounds.h"
#include "eval/metric_category.h"
#include "eval/metric_contact.h"
#include "eval/metric_overlap.h"
#include "eval/metric_walk.h"
#include "infer/model_set.h"
#include "infer/pipeline.h"
#include "infer/scene_request.h"
#include "monitor/size_metrics.h"
#include "relation/vae_eval.h"
#include "train/latent_probe.h"
#include "train/stage_task.h"
#include "train/vae_task.h"

namespace caslayout::monitor {

namespace {

namespace fs = std::filesystem;
using diffusion::StageId;
using train::Scores;
using train::Split;

// The first n val rooms (TrainData has fitted them to the slots as for training).
std::vector<data::Room> first_val_rooms(const train::TrainConfig& cfg, const train::TrainData& data) {
  const std::vector<data::Room>& all = data.rooms(Split::Val);
  if (all.empty())
    throw InputError(SourceLoc{cfg.data_path, 0, 0, "val_split"},
                     "sampled validation needs val rooms (split \"" + cfg.val_split + "\" has none); set "
                     "\"logging\": {\"sample_metrics\": false} to train without it");
  const ptrdiff_t n = std::min<ptrdiff_t>(cfg.sample_rooms, static_cast<ptrdiff_t>(all.size()));
  return {all.begin(), all.begin() + n};
}

// A model-set folder of symbolic links (<stage dir>/model.ckpt -> a file), so that
// the weights being scored load through infer::ModelSet like any finished run.
class LinkedModelSet {
 public:
  explicit LinkedModelSet(std::string root) : root_(std::move(root)) {}
  void link(const std::string& stage_dir, const std::string& file) {
    const fs::path d = fs::path(root_) / stage_dir, l = d / "model.ckpt";
    fs::create_directories(d);
    std::error_code ec;
    fs::remove(l, ec);
    fs::create_symlink(fs::absolute(file), l);
  }
  std::unique_ptr<infer::ModelSet> load(std::vector<StageId> required, bool vae) const {
    infer::LoadModelsOptions o;
    o.required = std::move(required);
    o.require_vae = vae;
    auto ms = infer::ModelSet::load(root_, o);
    std::error_code ec;
    fs::remove_all(root_, ec);  // the weights are in memory now; no dangling links in the run folder
    return ms;
  }

 private:
  std::string root_;
};

infer::PipelineOptions pipeline_options(const train::TrainConfig& cfg, StageId first, StageId last) {
  infer::PipelineOptions po;
  po.sampler = diffusion::sampler_preset(cfg.sample_sampler);
  po.sampler.num_steps = cfg.sample_steps;
  po.seed = cfg.sample_seed;
  po.layout_guidance = cfg.sample_layout_guidance;
  po.batch = 32;
  po.first = first;
  po.last = last;
  return po;
}

std::string describe_settings(const train::TrainConfig& cfg, size_t rooms) {
  std::ostringstream os;
  os << rooms << " val rooms, " << cfg.sample_sampler << " " << cfg.sample_steps << " steps, seed " << cfg.sample_seed;
  if (cfg.sample_layout_guidance > 0) os << ", layout guidance " << cfg.sample_layout_guidance;
  return os.str();
}

// Each room's objects as requests with the given attributes kept.
std::vector<infer::SceneRequest> object_requests(const std::vector<data::Room>& rooms, uint8_t keep,
                                                 const std::vector<relation::RelationGraph>* graphs) {
  std::vector<infer::SceneRequest> out;
  for (size_t k = 0; k < rooms.size(); ++k) {
    infer::SceneRequest r;
    r.uid = rooms[k].uid + "#0";
    r.room = rooms[k];
    r.add_objects = false;
    for (const auto& o : rooms[k].objects) r.objects.push_back({o, keep});
    if (graphs) r.graph = std::make_shared<relation::RelationGraph>((*graphs)[k]);
    out.push_back(std::move(r));
  }
  return out;
}

Scores layout_scores(const std::vector<data::Room>& rooms) {
  const double out = eval::out_of_bounds(rooms).rate_exact(), iou = eval::pairwise_overlap(rooms).aabb,
               walk = eval::walkable(rooms).paper;
  const eval::ContactTally contact = eval::wall_contact(rooms);
  return {{"r_out", out},
          {"iou_aabb", iou},
          {"r_walk", walk},
          {"layout_error", out + 10 * iou + (1 - walk)},
          {"wall_contact", contact.rate(contact.touching)}};
}

relation::VaeBatchSpec vae_spec(const train::TrainConfig& cfg, const train::TrainData& data) {
  return relation::vae_batch_spec(train::resolve_vae_config(cfg), data.vocab(), data.normalizer().elements);
}

// The VAE's edge accuracy over every val room's sparse graph (an encode and a decode
// each, cheap beside the sampling).
double val_edge_accuracy(const relation::RelationVae& vae, const train::TrainData& data,
                         const relation::VaeBatchSpec& spec) {
  const auto& rooms = data.rooms(Split::Val);
  const auto& graphs = data.graphs(Split::Val);
  CL_CHECK(graphs.size() == rooms.size(), "the VAE's edge accuracy needs the val rooms' graphs");
  std::vector<relation::VaeRoom> view;
  for (size_t k = 0; k < rooms.size(); ++k) view.push_back({&rooms[k], &graphs[k], {}});
  return relation::evaluate_vae(vae, view, spec, relation::VaeEvalOptions{64, true, 1}).edge_overall();
}

// ---- box, cotrain, relation_latent ---------------------------------------------------

class LayoutValidator final : public train::SampledValidator {
 public:
  LayoutValidator(const std::string& task, const train::TrainConfig& cfg, const train::TrainData& data,
                  const std::string& out_dir)
      : task_(task),
        cfg_(cfg),
        out_dir_(out_dir),
        data_(data),
        rooms_(first_val_rooms(cfg, data)),
        set_(out_dir + "/" + task + "/.sample_set") {
    CL_CHECK(data.graphs(Split::Val).size() == data.rooms(Split::Val).size(),
             "sampled validation of ", task, " needs the val rooms' relation graphs");
    if (task_ == "box" || task_ == "cotrain") {
      probe_data_ = train::probe_data(cfg, cfg.val_split, false, data.normalizer(), &probe_cfg_);
      Rng init(0);  // overwritten by every load
      vae_ = std::make_unique<train::RelationVaeTask>(train::resolve_vae_config(cfg), data.vocab(),
                                                      data.normalizer().elements, init);
      box_ = std::make_unique<train::StageTask>(diffusion::stage_spec_by_name("box"), cfg.model,
                                                train::stage_task_options(cfg, task_), init);
    }
    // The ablation's box stage reads a frozen VAE: its weights do not change while the stage trains.
    if (task_ == "box") vae_->load_model(CheckpointReader(out_dir_ + "/vae/model.ckpt"), "model");
    if (task_ == "cotrain") spec_ = vae_spec(cfg, data);
  }

  Scores reference() override { return layout_scores(rooms_); }

  Scores score(const std::string& file) override {
    const bool s3 = task_ == "relation_latent";
    set_.link(task_, file);
    if (s3) link_box_stage();
    if (task_ == "box") set_.link("vae", out_dir_ + "/vae/model.ckpt");
    const auto models = set_.load({StageId::Box}, !s3);
    const StageId first = s3 ? StageId::RelationLatent : StageId::Box;
    const auto requests = object_requests(rooms_, infer::kKeepType | infer::kKeepSize, s3 ? nullptr : &data_.graphs(Split::Val));
    const infer::PipelineResult res = infer::run_pipeline(*models, requests, pipeline_options(cfg_, first, StageId::Box));
    Scores sc = layout_scores(res.rooms);
    if (box_) append_x0_errors(file, &sc);
    if (task_ == "cotrain") sc.emplace_back("edge_acc", val_edge_accuracy(models->vae(), data_, spec_));
    return sc;
  }

  std::string describe() const override { return describe_settings(cfg_, rooms_.size()); }

 private:
  // relation_latent samples S3 and places with the run's box stage: cotrain, or the ablation's box + vae.
  void link_box_stage() {
    const std::string cot = out_dir_ + "/cotrain/model.ckpt";
    if (fs::exists(cot)) return set_.link("cotrain", cot);
    set_.link("box", out_dir_ + "/box/model.ckpt");
    set_.link("vae", out_dir_ + "/vae/model.ckpt");
  }

  void append_x0_errors(const std::string& file, Scores* sc) {
    const CheckpointReader r(file);
    box_->load_model(r, inference_weights_prefix(r));
    if (task_ == "cotrain") vae_->load_model(r, inference_weights_prefix(r));
    vae_->set_training(false);
    box_->set_training(false);
    train::LatentProbeOptions po;
    po.split = cfg_.val_split;
    po.timesteps = {100, 300, 600};
    po.max_rooms = cfg_.sample_rooms;
    po.seed = cfg_.sample_seed;
    po.mean_only = true;
    const train::LatentProbeReport rep = train::probe_latents(*vae_, *box_, probe_cfg_, *probe_data_, po);
    for (const auto& row : rep.rows) sc->emplace_back("x0_trans_t" + std::to_string(row.t), row.translation[0]);
  }

  std::string task_;
  const train::TrainConfig& cfg_;
  std::string out_dir_;
  const train::TrainData& data_;
  std::vector<data::Room> rooms_;  // the first sample_rooms val rooms; their graphs lead data_.graphs(Val)
  LinkedModelSet set_;
  train::TrainConfig probe_cfg_;
  std::unique_ptr<train::TrainData> probe_data_;
  std::unique_ptr<train::RelationVaeTask> vae_;
  std::unique_ptr<train::StageTask> box_;
  relation::VaeBatchSpec spec_;
};

// ---- type -----------------------------------------------------------------------------

double mean_objects(const std::vector<data::Room>& rooms) {
  double n = 0;
  for (const auto& r : rooms) n += static_cast<double>(r.objects.size());
  return rooms.empty() ? 0.0 : n / static_cast<double>(rooms.size());
}

class TypeValidator final : public train::SampledValidator {
 public:
  TypeValidator(const train::TrainConfig& cfg, const train::TrainData& data, const std::string& out_dir)
      : cfg_(cfg),
        vocab_(data.vocab()),
        rooms_(first_val_rooms(cfg, data)),
        train_classes_(eval::class_distribution(data.rooms(Split::Train), data.vocab())),
        train_objects_(mean_objects(data.rooms(Split::Train))),
        train_counts_(eval::count_histograms(data.rooms(Split::Train), data.vocab())),
        set_(out_dir + "/type/.sample_set") {}

  Scores reference() override { return scores(rooms_); }

  Scores score(const std::string& file) override {
    set_.link("type", file);
    const auto models = set_.load({StageId::Type}, false);
    std::vector<infer::SceneRequest> requests;
    for (const auto& r : rooms_) {
      infer::SceneRequest q;
      q.uid = r.uid + "#0";
      q.room = r;
      requests.push_back(std::move(q));
    }
    return scores(infer::run_pipeline(*models, requests, pipeline_options(cfg_, StageId::Type, StageId::Type)).rooms);
  }

  std::string describe() const override { return describe_settings(cfg_, rooms_.size()); }

 private:
  Scores scores(const std::vector<data::Room>& rooms) const {
    const double per_room = mean_objects(rooms);
    return {{"tkl", eval::category_kl(train_classes_, eval::class_distribution(rooms, vocab_))},
            {"objects_per_room", per_room},
            {"objects_error", std::fabs(per_room / train_objects_ - 1.0)},
            {"count_kl", eval::count_kl(train_counts_, eval::count_histograms(rooms, vocab_), train_classes_)}};
  }

  const train::TrainConfig& cfg_;
  const data::Vocab& vocab_;
  std::vector<data::Room> rooms_;
  std::vector<double> train_classes_;
  double train_objects_;
  eval::CountHistogram train_counts_;
  LinkedModelSet set_;
};

// ---- property -------------------------------------------------------------------------

class PropertyValidator final : public train::SampledValidator {
 public:
  PropertyValidator(const train::TrainConfig& cfg, const train::TrainData& data, const std::string& out_dir)
      : cfg_(cfg), rooms_(first_val_rooms(cfg, data)), set_(out_dir + "/property/.sample_set") {
    sizes_ = size_table(data.rooms(Split::Train));
  }

  Scores reference() override { return scores(rooms_); }

  Scores score(const std::string& file) override {
    set_.link("property", file);
    const auto models = set_.load({StageId::Property}, false);
    const auto requests = object_requests(rooms_, infer::kKeepType, nullptr);
    const auto res = infer::run_pipeline(*models, requests, pipeline_options(cfg_, StageId::Property, StageId::Property));
    return scores(res.rooms);
  }

  std::string describe() const override { return describe_settings(cfg_, rooms_.size()); }

 private:
  Scores scores(const std::vector<data::Room>& rooms) const {
    return {{"size_error", size_error(rooms, sizes_)}, {"size_shift", size_shift(rooms, sizes_)}};
  }

  const train::TrainConfig& cfg_;
  std::vector<data::Room> rooms_;
  SizeTable sizes_;
  LinkedModelSet set_;
};

// ---- vae ------------------------------------------------------------------------------

class VaeValidator final : public train::SampledValidator {
 public:
  VaeValidator(const train::TrainConfig& cfg, const train::TrainData& data)
      : data_(data), spec_(vae_spec(cfg, data)) {}

  Scores reference() override { return {}; }  // a real graph reconstructs itself: nothing to draw

  Scores score(const std::string& file) override {
    relation::VaeCheckpoint meta;
    const auto vae = relation::load_vae_checkpoint(file, &meta);
    return {{"edge_acc", val_edge_accuracy(*vae, data_, spec_)}};
  }

  std::string describe() const override {
    return std::to_string(data_.rooms(Split::Val).size()) + " val rooms' graphs, slot seed 1";
  }

 private:
  const train::TrainData& data_;
  relation::VaeBatchSpec spec_;
};

}  // namespace

std::unique_ptr<train::SampledValidator> make_sampled_validator(const std::string& task,
                                                                const train::TrainConfig& cfg,
                                                                const train::TrainData& data,
                                                                const std::string& out_dir) {
  if (task == "type") return std::make_unique<TypeValidator>(cfg, data, out_dir);
  if (task == "property") return std::make_unique<PropertyValidator>(cfg, data, out_dir);
  if (task == "box" || task == "cotrain" || task == "relation_latent")
    return std::make_unique<LayoutValidator>(task, cfg, data, out_dir);
  if (task == "vae") return std::make_unique<VaeValidator>(cfg, data);
  return nullptr;
}

}  // namespace caslayout::monitor
