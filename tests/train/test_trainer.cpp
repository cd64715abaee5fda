// The one Trainer loop: exact resume after an interruption, the NaN guard,
// refusing to overwrite a run, and checkpoints that rebuild the network alone.
#include <catch2/catch.hpp>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/checkpoint_io.h"
#include "core/error.h"
#include "core/ops/elementwise.h"
#include "core/train_checkpoint.h"
#include "diffusion/denoiser.h"
#include "diffusion/denoiser_config.h"
#include "train/recipe.h"
#include "train/stage_task.h"
#include "train/trainer.h"
#include "train/vae_task.h"
#include "train_test_util.h"

using namespace caslayout;
using namespace caslayout::train;
using diffusion::StageId;

namespace {

struct Run {
  std::vector<StepRecord> steps;
  RunResult result;
};

// A fresh task of `name` (type, cotrain) trained in dir up to `steps`, stopping
// (as Ctrl-C does) after update `stop_at` if > 0.
Run run_task(const std::string& name, const TrainConfig& cfg, const TrainData& data, const std::string& dir,
             int64_t steps, bool resume, int64_t stop_at, std::vector<int64_t> cosine_restarts = {}) {
  Rng init(1);
  std::unique_ptr<StageTask> stage;
  std::unique_ptr<RelationVaeTask> vae;
  std::unique_ptr<CoTrainTask> co;
  TrainTask* task = nullptr;
  if (name == "cotrain") {
    vae = std::make_unique<RelationVaeTask>(resolve_vae_config(cfg), data.vocab(), data.normalizer().elements, init);
    stage = std::make_unique<StageTask>(diffusion::stage_spec(StageId::Box), cfg.model, stage_task_options(cfg, "box"), init);
    co = std::make_unique<CoTrainTask>(*vae, *stage, 1.0, 1.0, CotrainLatent::Sample);
    task = co.get();
  } else {
    stage = std::make_unique<StageTask>(diffusion::stage_spec_by_name(name), cfg.model, stage_task_options(cfg, name), init);
    task = stage.get();
  }
  std::atomic<bool> stop{false};
  Run run;
  RunOptions ro;
  ro.dir = dir;
  ro.steps = steps;
  ro.cosine_restarts = cosine_restarts;
  ro.batch_size = cfg.batch_size;
  ro.resume = resume;
  ro.stop = &stop;
  ro.header = data_header(data, cfg);
  ro.on_step = [&](const StepRecord& r) {
    run.steps.push_back(r);
    if (r.step == stop_at) stop = true;
  };
  run.result = Trainer(*task, data, cfg, ro).run();
  return run;
}

std::vector<nlohmann::json> read_log(const std::string& path, bool drop_time) {
  std::vector<nlohmann::json> out;
  std::ifstream f(path);
  for (std::string line; std::getline(f, line);) {
    auto j = nlohmann::json::parse(line);
    if (drop_time) j.erase("time_s");
    out.push_back(j);
  }
  return out;
}

}  // namespace

TEST_CASE("trainer: a resumed run reproduces the uninterrupted run's next 20 losses bit for bit", "[train][resume]") {
  testing::OneThread one;
  TrainConfig cfg = testing::tiny_config();
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr);
  for (const std::string name : {"type", "cotrain"}) {
    INFO(name);
    const std::string a_dir = testing::scratch_dir("resume_a_" + name), b_dir = testing::scratch_dir("resume_b_" + name);
    Run a = run_task(name, cfg, data, a_dir, 30, false, 0);
    REQUIRE(a.result.status == RunStatus::Completed);
    REQUIRE(a.steps.size() == 30);
    Run b = run_task(name, cfg, data, b_dir, 30, false, 10);
    REQUIRE(b.result.status == RunStatus::Interrupted);
    REQUIRE(b.result.step == 10);
    REQUIRE(std::filesystem::exists(b_dir + "/step_00000010.ckpt"));
    Run c = run_task(name, cfg, data, b_dir, 30, true, 0);
    REQUIRE(c.result.status == RunStatus::Completed);
    REQUIRE(c.steps.size() == 20);
    for (size_t i = 0; i < 20; ++i) {
      INFO("step " << c.steps[i].step);
      REQUIRE(c.steps[i].step == a.steps[10 + i].step);
      REQUIRE(c.steps[i].loss == a.steps[10 + i].loss);  // bit-exact, not approximately
      REQUIRE(c.steps[i].terms == a.steps[10 + i].terms);
      REQUIRE(c.steps[i].grad_norm == a.steps[10 + i].grad_norm);
    }
    // The log of the resumed run is the uninterrupted one (train and val lines).
    REQUIRE(read_log(b_dir + "/log.jsonl", true) == read_log(a_dir + "/log.jsonl", true));
    // The losses move (the check above is not comparing constants).
    REQUIRE(a.steps.front().loss != a.steps.back().loss);
  }
}

TEST_CASE("trainer: cosine warm restarts at R1, R2 are an R1-step run resumed to R2, then to the end",
          "[train][resume]") {
  // The recipe of the shipped living-room VAE (8000 steps, resumed to 12000, then
  // to 20000) as one run: stages.vae.cosine_restart_at [8000, 12000].
  testing::OneThread one;
  TrainConfig cfg = testing::tiny_config();
  cfg.lr.shape = nn::LrShape::Cosine;
  cfg.lr.warmup_steps = 2;
  cfg.lr.total_steps = 0;  // the run's steps
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr);
  const std::string a_dir = testing::scratch_dir("restart_a"), b_dir = testing::scratch_dir("restart_b");
  Run first = run_task("type", cfg, data, a_dir, 8, false, 0);
  REQUIRE(first.result.status == RunStatus::Completed);
  Run second = run_task("type", cfg, data, a_dir, 12, true, 0);
  REQUIRE(second.steps.size() == 4);
  Run third = run_task("type", cfg, data, a_dir, 16, true, 0);
  REQUIRE(third.steps.size() == 4);
  Run one_run = run_task("type", cfg, data, b_dir, 16, false, 0, {8, 12});
  REQUIRE(one_run.steps.size() == 16);
  for (size_t i = 0; i < 16; ++i) {
    const StepRecord& r = i < 8 ? first.steps[i] : i < 12 ? second.steps[i - 8] : third.steps[i - 12];
    INFO("step " << r.step);
    REQUIRE(one_run.steps[i].lr == r.lr);
    REQUIRE(one_run.steps[i].loss == r.loss);  // bit-exact
  }
  REQUIRE(one_run.steps[8].lr > one_run.steps[7].lr);  // the restarts
  REQUIRE(one_run.steps[12].lr > one_run.steps[11].lr);
}

TEST_CASE("trainer: a step checkpoint's inference weights are its EMA weights, not the live ones", "[train][checkpoint]") {
  TrainConfig cfg = testing::tiny_config();
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{false, true, "", ""}, nullptr);
  const std::string dir = testing::scratch_dir("ema_prefix");
  Run r = run_task("type", cfg, data, dir, 12, false, 0);
  REQUIRE(r.result.status == RunStatus::Completed);
  const CheckpointReader step(dir + "/step_00000012.ckpt"), model(dir + "/model.ckpt");
  REQUIRE(inference_weights_prefix(step) == "ema");
  REQUIRE(inference_weights_prefix(model) == "model");
  // Both were written at step 12: the step file's EMA weights are the inference file's weights,
  // and its live weights are something else.
  int compared = 0, live_differs = 0;
  for (const CheckpointEntry& e : model.entries()) {
    REQUIRE(e.name.rfind("model.", 0) == 0);
    const std::string rest = e.name.substr(6);
    const Tensor want = model.read(e.name), ema = step.read("ema." + rest), live = step.read("model." + rest);
    REQUIRE(want.numel() == ema.numel());
    for (int64_t i = 0; i < want.numel(); ++i) REQUIRE(ema[i] == want[i]);
    bool same = true;
    for (int64_t i = 0; i < want.numel() && same; ++i) same = live[i] == want[i];
    live_differs += !same;
    ++compared;
  }
  CHECK(compared > 10);
  CHECK(live_differs > 0);
}

TEST_CASE("trainer: checkpoints rebuild the network from the file alone", "[train][checkpoint]") {
  TrainConfig cfg = testing::tiny_config();
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{false, true, "", ""}, nullptr);
  const std::string dir = testing::scratch_dir("header");
  Run r = run_task("property", cfg, data, dir, 12, false, 0);
  REQUIRE(r.result.status == RunStatus::Completed);
  REQUIRE(r.result.val_loss.has_value());
  CheckpointReader ck(dir + "/model.ckpt");
  const auto& m = ck.meta();
  REQUIRE(m["format"] == "caslayout-train-checkpoint");
  REQUIRE(m["task"] == "property");
  REQUIRE(m["inference_weights"] == "ema");
  REQUIRE(m["task_header"]["stage"] == "property");
  REQUIRE(m["task_header"]["time_input"] == "index");
  REQUIRE(m["task_header"]["diffusion"]["num_train_steps"] == 1000);
  REQUIRE(m["data"]["vocab"]["classes"].size() == 21);
  REQUIRE(m["data"]["vocab"]["node_types"].size() == 25);
  REQUIRE(m["data"]["normalizer"].contains("furniture"));
  REQUIRE(m["data"]["slots"]["n_max"] == 24);
  // The stored model config rebuilds the network, whose tensors load exactly.
  const std::string mc_path = dir + "/model_config.json";
  std::ofstream(mc_path) << m["task_header"]["model_config"].dump(2);
  diffusion::ModelConfig mc = diffusion::load_model_config(mc_path);
  Rng rng(99);
  diffusion::StageDenoiser net(diffusion::stage_spec_by_name(m["task_header"]["stage"]), mc.denoiser, rng);
  net.load_state(ck, "model.denoiser");
  // The full checkpoint has the moments and EMA as well; model.ckpt only the weights.
  CheckpointReader full(Trainer::latest_checkpoint(dir));
  REQUIRE(full.meta()["completed"] == true);
  REQUIRE(full.meta()["step"] == 12);
  REQUIRE(full.find("adamw.m.denoiser.head_eps.weight") != nullptr);
  REQUIRE(full.find("ema.denoiser.head_eps.weight") != nullptr);
  REQUIRE(ck.find("adamw.m.denoiser.head_eps.weight") == nullptr);
  // model.ckpt holds the EMA weights, not the live ones.
  Tensor ema = full.read("ema.denoiser.head_eps.weight"), live = full.read("model.denoiser.head_eps.weight");
  REQUIRE(ck.read("model.denoiser.head_eps.weight").to_vector() == ema.to_vector());
  REQUIRE(ema.to_vector() != live.to_vector());
  // A second run in the same directory without --resume is refused.
  REQUIRE_THROWS_WITH(run_task("property", cfg, data, dir, 12, false, 0), Catch::Contains("--resume"));
  // Resuming a completed run does nothing.
  Run again = run_task("property", cfg, data, dir, 12, true, 0);
  REQUIRE(again.steps.empty());
  REQUIRE(again.result.status == RunStatus::Completed);
  // The model config reads from the header in memory as from the file.
  const diffusion::ModelConfig mj =
      diffusion::model_config_from_json(m["task_header"]["model_config"], dir + "/model.ckpt /task_header/model_config");
  REQUIRE(mj.denoiser.d_model == mc.denoiser.d_model);
  REQUIRE(mj.denoiser.blocks == mc.denoiser.blocks);
  REQUIRE(mj.denoiser.ffn_hidden == mc.denoiser.ffn_hidden);
  // A header field of the wrong type is bad input naming the field and what was expected.
  const std::string latest = Trainer::latest_checkpoint(dir);
  {
    CheckpointWriter w;
    std::vector<Tensor> keep;  // the writer holds handles; the data must live until write()
    {
      CheckpointReader rd(latest);
      w.meta() = rd.meta();
      for (const auto& e : rd.entries()) {
        keep.push_back(rd.read(e.name));
        w.add(e.name, keep.back());
      }
    }
    w.meta()["step"] = "12";
    w.write(latest);
  }
  REQUIRE_THROWS_AS(run_task("property", cfg, data, dir, 12, true, 0), InputError);
  REQUIRE_THROWS_WITH(run_task("property", cfg, data, dir, 12, true, 0),
                      Catch::Contains("meta/step") && Catch::Contains("expected a whole number"));
}

namespace {

// Turns the k-th training loss into NaN (a diverging run).
class PoisonTask : public TrainTask {
 public:
  PoisonTask(StageTask& inner, int at) : inner_(inner), at_(at) {}
  std::string name() const override { return inner_.name(); }
  std::vector<nn::NamedParam> parameters() const override { return inner_.parameters(); }
  LossTerms loss(const TrainBatch& b, const TaskRandom& r) override {
    LossTerms lt = inner_.loss(b, r);
    if (training_ && ++calls_ == at_) {
      lt.total = mul(lt.total, Var(Tensor::full({1}, std::numeric_limits<float>::quiet_NaN())));
      lt.terms[0].second = lt.total;
    }
    return lt;
  }
  void set_training(bool on) override { training_ = on, inner_.set_training(on); }
  void save_model(CheckpointWriter& w, const std::string& p) const override { inner_.save_model(w, p); }
  void load_model(const CheckpointReader& r, const std::string& p) override { inner_.load_model(r, p); }
  nlohmann::json header() const override { return inner_.header(); }

 private:
  StageTask& inner_;
  int at_, calls_ = 0;
  bool training_ = true;
};

}  // namespace

TEST_CASE("trainer: a non-finite loss writes a debug checkpoint and stops with a clear message", "[train][nan]") {
  TrainConfig cfg = testing::tiny_config();
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{false, true, "", ""}, nullptr);
  Rng init(1);
  StageTask stage(diffusion::stage_spec(StageId::Type), cfg.model, stage_task_options(cfg, "type"), init);
  PoisonTask task(stage, 4);
  const std::string dir = testing::scratch_dir("nan");
  RunOptions ro;
  ro.dir = dir;
  ro.steps = 20;
  ro.batch_size = 4;
  RunResult r = Trainer(task, data, cfg, ro).run();
  REQUIRE(r.status == RunStatus::NonFinite);
  REQUIRE(r.step == 3);
  INFO(r.message);
  REQUIRE(r.message.find("step 4") != std::string::npos);
  REQUIRE(r.message.find("non-finite loss") != std::string::npos);
  const std::string dbg = dir + "/debug/step_00000004.ckpt";
  REQUIRE(r.message.find(dbg) != std::string::npos);
  CheckpointReader ck(dbg);
  REQUIRE(ck.meta()["debug"]["batch_rooms"].size() == 4);
  REQUIRE(ck.meta()["step"] == 3);
  // The parameters in it are the finite ones from before the failed step.
  Tensor w = ck.read("model.denoiser.head_eps.weight");
  for (int64_t i = 0; i < w.numel(); ++i) REQUIRE(std::isfinite(w[i]));
  auto log = read_log(dir + "/log.jsonl", false);
  REQUIRE(log.back()["split"] == "error");
}
