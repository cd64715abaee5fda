// Sampled validation in the Trainer (train/sample_metrics.h): the sample lines of
// the log, their survival across a resume, and logging.keep_best's best.ckpt. The
// scores come from a scripted validator that reads the step out of the weights file
// it is given, so every check here is about the trainer, not about the sampler
// (tests/monitor scores real samples).
#include <catch2/catch.hpp>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>

#include "core/checkpoint_io.h"
#include "core/error.h"
#include "diffusion/stage_spec.h"
#include "train/recipe.h"
#include "train/sample_metrics.h"
#include "train/stage_task.h"
#include "train/trainer.h"
#include "train_test_util.h"

using namespace caslayout;
using namespace caslayout::train;

namespace {

// A hand-made log of scores: r_out and r_walk by step.
const std::map<int64_t, std::pair<double, double>> kScript = {
    {5, {0.50, 0.90}}, {10, {0.30, 0.20}}, {15, {0.40, 0.95}}, {20, {0.35, 0.10}}};

class ScriptedValidator final : public SampledValidator {
 public:
  Scores reference() override { return {{"r_out", 0.25}, {"r_walk", 0.93}}; }
  Scores score(const std::string& file) override {
    ++calls;
    const int64_t step = CheckpointReader(file).meta().at("step").get<int64_t>();
    const auto it = kScript.find(step);
    REQUIRE(it != kScript.end());
    return {{"r_out", it->second.first}, {"r_walk", it->second.second}};
  }
  std::string describe() const override { return "scripted"; }
  int calls = 0;
};

struct Result {
  RunResult run;
  int calls = 0;
};

// The type stage trained in dir to 20 steps with sampled validation every 5 steps,
// stopped (as Ctrl-C does) after update stop_at if > 0.
Result run_sampled(const TrainConfig& cfg, const TrainData& data, const std::string& dir, bool resume,
                   int64_t stop_at, const std::string& keep_best) {
  Rng init(1);
  StageTask task(diffusion::stage_spec_by_name("type"), cfg.model, stage_task_options(cfg, "type"), init);
  ScriptedValidator v;
  std::atomic<bool> stop{false};
  RunOptions ro;
  ro.dir = dir;
  ro.steps = 20;
  ro.batch_size = cfg.batch_size;
  ro.resume = resume;
  ro.stop = &stop;
  ro.header = data_header(data, cfg);
  ro.sampler = &v;
  ro.keep_best = keep_best;
  ro.on_step = [&](const StepRecord& r) {
    if (r.step == stop_at) stop = true;
  };
  Result res;
  res.run = Trainer(task, data, cfg, ro).run();
  res.calls = v.calls;
  return res;
}

// The log's lines of one split, without the wall-clock fields.
std::vector<nlohmann::json> lines(const std::string& dir, const std::string& split = "") {
  std::vector<nlohmann::json> out;
  std::ifstream f(dir + "/log.jsonl");
  for (std::string line; std::getline(f, line);) {
    auto j = nlohmann::json::parse(line);
    j.erase("time_s");
    j.erase("seconds");
    if (split.empty() || j["split"] == split) out.push_back(j);
  }
  return out;
}

TrainConfig sampled_config() {
  TrainConfig cfg = testing::tiny_config();
  cfg.sample_every = 5;
  cfg.checkpoint_every = 5;
  cfg.keep_checkpoints = 10;
  return cfg;
}

}  // namespace

TEST_CASE("sampled validation: one sample line every sample_every steps and one reference line", "[train][sample]") {
  testing::OneThread one;
  const TrainConfig cfg = sampled_config();
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{false, true, "", ""}, nullptr);
  const std::string dir = testing::scratch_dir("sampled_lines");
  const Result r = run_sampled(cfg, data, dir, false, 0, "");
  REQUIRE(r.run.status == RunStatus::Completed);
  REQUIRE(r.calls == 4);
  REQUIRE(r.run.sample_runs == 4);
  const auto ref = lines(dir, "sample_reference");
  REQUIRE(ref.size() == 1);
  CHECK(ref[0]["r_out"] == 0.25);
  const auto s = lines(dir, "sample");
  REQUIRE(s.size() == 4);
  for (size_t i = 0; i < s.size(); ++i) {
    const int64_t step = static_cast<int64_t>(5 * (i + 1));
    CHECK(s[i]["step"] == step);
    CHECK(s[i]["r_out"] == kScript.at(step).first);
  }
  // The weights file is scored and removed: no stray files in the run folder.
  CHECK_FALSE(std::filesystem::exists(dir + "/sample_weights.ckpt"));
  CHECK_FALSE(std::filesystem::exists(Trainer::best_checkpoint(dir)));  // keep_best off
}

TEST_CASE("sampled validation: a resumed run neither duplicates nor loses sample lines", "[train][sample][resume]") {
  testing::OneThread one;
  const TrainConfig cfg = sampled_config();
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{false, true, "", ""}, nullptr);
  const std::string a = testing::scratch_dir("sampled_whole"), b = testing::scratch_dir("sampled_resumed");
  REQUIRE(run_sampled(cfg, data, a, false, 0, "r_out").run.status == RunStatus::Completed);
  // Stopped at 12: the sample line of step 10 is before the checkpoint of step 12.
  const Result first = run_sampled(cfg, data, b, false, 12, "r_out");
  REQUIRE(first.run.status == RunStatus::Interrupted);
  REQUIRE(first.calls == 2);
  const Result second = run_sampled(cfg, data, b, true, 0, "r_out");
  REQUIRE(second.run.status == RunStatus::Completed);
  REQUIRE(second.calls == 2);  // steps 15 and 20 only
  CHECK(lines(b, "sample") == lines(a, "sample"));
  CHECK(lines(b, "sample_reference").size() == 1);  // not logged again at the resume
  CHECK(lines(b) == lines(a));

  SECTION("a crash after a sample line: the resume cuts it back and writes it once") {
    const std::string c = testing::scratch_dir("sampled_cut");
    TrainConfig late = cfg;
    late.checkpoint_every = 10;
    REQUIRE(run_sampled(late, data, c, false, 17, "r_out").run.status == RunStatus::Interrupted);
    // As if killed at 17 without its checkpoint: the newest is step 10's, the log holds step 15's sample.
    std::filesystem::remove(c + "/step_00000017.ckpt");
    REQUIRE(lines(c, "sample").size() == 3);
    const Result again = run_sampled(late, data, c, true, 0, "r_out");
    REQUIRE(again.calls == 2);
    CHECK(lines(c, "sample") == lines(a, "sample"));
    CHECK(lines(c) == lines(a));
  }
}

TEST_CASE("sampled validation: keep_best keeps the checkpoint of the best score", "[train][sample][best]") {
  testing::OneThread one;
  const TrainConfig cfg = sampled_config();
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{false, true, "", ""}, nullptr);
  auto best_of = [](const std::string& dir) {
    return CheckpointReader(Trainer::best_checkpoint(dir)).meta().at("best");
  };
  SECTION("lower is better (r_out): step 10") {
    const std::string dir = testing::scratch_dir("best_r_out");
    const Result r = run_sampled(cfg, data, dir, false, 0, "r_out");
    const auto best = best_of(dir);
    CHECK(best["step"] == 10);
    CHECK(best["value"] == 0.30);
    CHECK(best["metric"] == "r_out");
    CHECK(CheckpointReader(Trainer::best_checkpoint(dir)).meta().at("step") == 10);  // the weights of step 10
    CHECK(r.run.best["step"] == 10);
  }
  SECTION("higher is better (r_walk): step 15") {
    const std::string dir = testing::scratch_dir("best_r_walk");
    run_sampled(cfg, data, dir, false, 0, "r_walk");
    CHECK(best_of(dir)["step"] == 15);
    CHECK(best_of(dir)["value"] == 0.95);
  }
  SECTION("across a resume the best so far is remembered") {
    const std::string dir = testing::scratch_dir("best_resumed");
    run_sampled(cfg, data, dir, false, 12, "r_out");
    CHECK(best_of(dir)["step"] == 10);
    run_sampled(cfg, data, dir, true, 0, "r_out");
    CHECK(best_of(dir)["step"] == 10);  // 0.40 and 0.35 after it are worse than 0.30
  }
}

TEST_CASE("best tracker: direction, missing and non-finite scores", "[train][sample][best]") {
  BestTracker lower("r_out", true);
  CHECK(lower.offer(1, {{"r_out", 0.5}}));
  CHECK_FALSE(lower.offer(2, {{"r_out", 0.5}}));  // a tie is not better
  CHECK_FALSE(lower.offer(3, {{"iou_aabb", 0.0}}));
  CHECK_FALSE(lower.offer(4, {{"r_out", std::nan("")}}));
  CHECK(lower.offer(5, {{"r_out", 0.4}}));
  CHECK(*lower.step() == 5);
  BestTracker again("r_out", true);
  again.restore(lower.to_json());
  CHECK(*again.step() == 5);
  CHECK_FALSE(again.offer(6, {{"r_out", 0.45}}));
  BestTracker other("tkl", true);
  other.restore(lower.to_json());  // another metric's best is not taken over
  CHECK_FALSE(other.step().has_value());
}

TEST_CASE("sampled metric names: every task's list, and which tasks log a metric", "[train][sample]") {
  CHECK(sample_metrics_of("cotrain").size() == 9);
  CHECK(sample_metrics_of("nope").empty());
  CHECK(tasks_logging("r_out") == std::vector<std::string>{"box", "cotrain", "relation_latent"});
  CHECK(tasks_logging("edge_acc") == std::vector<std::string>{"cotrain", "vae"});
  CHECK(tasks_logging("nope").empty());
}
