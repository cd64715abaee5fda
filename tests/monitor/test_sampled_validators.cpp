// The sampled validators (monitor/): each task's sample lines carry exactly the
// metrics train/sample_metrics.h names, finite; a score is a pure function of the
// weights file and the seed (the log's line of the last step is reproduced from the
// stage's model.ckpt, which holds the same EMA weights).
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/parallel.h"
#include "monitor/sampled_validators.h"
#include "train/recipe.h"
#include "train/sample_metrics.h"
#include "train/train_config.h"
#include "train/train_data.h"

using namespace caslayout;

namespace {

train::TrainConfig tiny(int steps) {
  train::TrainConfig cfg =
      train::load_train_config(std::string(CASLAYOUT_SOURCE_DIR) + "/tests/fixtures/train/tiny_train.json");
  for (auto& [name, run] : cfg.stages) run.steps = steps;
  cfg.sample_every = steps;
  cfg.sample_rooms = 4;
  cfg.sample_steps = 5;
  cfg.val_every = 0;
  return cfg;
}

std::string scratch(const std::string& name) {
  const std::string d = std::string(CASLAYOUT_BINARY_DIR) + "/test_monitor_scratch/" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

std::vector<nlohmann::json> lines(const std::string& file, const std::string& split) {
  std::vector<nlohmann::json> out;
  std::ifstream f(file);
  for (std::string line; std::getline(f, line);) {
    auto j = nlohmann::json::parse(line);
    if (j["split"] == split) out.push_back(j);
  }
  return out;
}

struct OneThread {
  int prev = num_threads();
  OneThread() { set_num_threads(1); }
  ~OneThread() { set_num_threads(prev); }
};

}  // namespace

TEST_CASE("sampled validators: every task logs its metrics, finite, with the real rooms' reference", "[monitor]") {
  OneThread one;
  const train::TrainConfig cfg = tiny(3);
  const std::string out = scratch("all_tasks");
  train::RecipeOptions ro;
  ro.out_dir = out;
  ro.tasks = {"type", "property", "vae", "cotrain", "relation_latent", "box"};
  ro.make_sampler = [&cfg](const std::string& task, const train::TrainData& d, const std::string& dir) {
    return monitor::make_sampled_validator(task, cfg, d, dir);
  };
  const auto sums = train::run_recipe(cfg, ro);
  REQUIRE(sums.size() == ro.tasks.size());
  for (const auto& task : ro.tasks) {
    INFO(task);
    const std::string log = out + "/" + task + "/log.jsonl";
    const auto s = lines(log, "sample");
    REQUIRE(s.size() == 1);
    CHECK(s[0]["step"] == 3);
    const auto& metrics = train::sample_metrics_of(task);
    REQUIRE(!metrics.empty());
    size_t with_reference = 0;
    for (const auto& m : metrics) {
      INFO(m.name);
      REQUIRE(s[0].contains(m.name));
      CHECK(std::isfinite(s[0][m.name].get<double>()));
      with_reference += m.has_reference ? 1 : 0;
    }
    CHECK(s[0].size() == metrics.size() + 3);  // + split, step, seconds
    const auto ref = lines(log, "sample_reference");
    CHECK(ref.size() == (with_reference ? 1u : 0u));
    for (const auto& r : ref)
      for (const auto& m : metrics)
        if (m.has_reference) CHECK(std::isfinite(r[m.name].get<double>()));
    CHECK_FALSE(std::filesystem::exists(out + "/" + task + "/.sample_set"));
  }
  // The real val rooms are mostly inside their floors and hardly overlap.
  const auto ref = lines(out + "/cotrain/log.jsonl", "sample_reference").at(0);
  CHECK(ref["r_out"].get<double>() < 0.5);
  CHECK(ref["iou_aabb"].get<double>() < 0.05);

  SECTION("a score is a function of the weights and the seed") {
    train::TrainData data(cfg, cfg.model.denoiser.n_max, train::TrainDataOptions{true, true, "", ""}, nullptr);
    const auto v = monitor::make_sampled_validator("cotrain", cfg, data, out);
    const train::Scores a = v->score(out + "/cotrain/model.ckpt"), b = v->score(out + "/cotrain/model.ckpt");
    CHECK(a == b);
    const auto logged = lines(out + "/cotrain/log.jsonl", "sample").at(0);
    for (const auto& [name, value] : a) CHECK(logged[name].get<double>() == value);  // the same EMA weights
    train::TrainConfig other = cfg;
    other.sample_seed = cfg.sample_seed + 1;
    const auto w = monitor::make_sampled_validator("cotrain", other, data, out);
    CHECK(w->score(out + "/cotrain/model.ckpt") != a);
  }
}
