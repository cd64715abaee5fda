// Training configs: every shipped config parses against its model config, and
// bad configs fail with the file, the JSON pointer and what was expected.
#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "train/recipe.h"
#include "train/stage_task.h"
#include "train/train_config.h"
#include "train_test_util.h"

using namespace caslayout;
using namespace caslayout::train;

namespace {

std::string write_config(const std::string& name, const std::string& text) {
  std::string dir = testing::scratch_dir("config_" + name);
  std::string path = dir + "/" + name + ".json";
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST_CASE("train config: every shipped config loads and matches its model", "[train][config]") {
  const std::string dir = std::string(CASLAYOUT_SOURCE_DIR) + "/configs/train";
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    INFO(e.path().string());
    TrainConfig c = load_train_config(e.path().string());
    REQUIRE(c.model.room_type == c.room_type);
    for (const auto& t : recipe_task_names()) REQUIRE(c.stage(t).steps > 0);
    REQUIRE(std::filesystem::exists(c.data_path));
    REQUIRE(std::filesystem::exists(c.relations_path));
    const bool paper = e.path().filename().string().find("paper") != std::string::npos;
    if (paper) {
      // docs/design/cascade.md §7: d = 512, batch 256, AdamW 1e-4, weight decay 0.02, EMA 0.9999.
      REQUIRE(c.model.denoiser.d_model == 512);
      REQUIRE(c.batch_size == 256);
      REQUIRE(c.adamw.lr == Approx(1e-4));
      REQUIRE(c.adamw.weight_decay == Approx(0.02));
      REQUIRE(c.ema.max_decay == Approx(0.9999));
    }
    ++n;
  }
  REQUIRE(n == 6);
}

TEST_CASE("train config: defaults follow docs/design/cascade.md §7", "[train][config]") {
  TrainConfig c = testing::tiny_config();
  REQUIRE(c.schedule.num_train_steps == 1000);
  REQUIRE(c.schedule.beta_start == Approx(1e-4));
  REQUIRE(c.schedule.beta_end == Approx(0.02));
  REQUIRE(c.adamw.beta1 == Approx(0.9));
  REQUIRE(c.adamw.beta2 == Approx(0.999));
  REQUIRE(c.grad_clip == Approx(10));
  REQUIRE(c.cotrain_vae_weight == 1.0);
  REQUIRE(c.cotrain_box_weight == 1.0);
  REQUIRE(c.recon_weight == 1.0);
  REQUIRE(expand_stage_argument("all") == std::vector<std::string>{"type", "property", "cotrain", "relation_latent"});
  REQUIRE_THROWS_AS(expand_stage_argument("boxes"), InputError);
}

TEST_CASE("train config: bad configs name the file, the field and the fix", "[train][config]") {
  const std::string model = testing::fixture("tiny_model.json");
  auto cfg = [&](const std::string& body) {
    return "{\"room_type\": \"bedroom\", \"model\": \"" + model + "\"" + body + "}";
  };
  std::string e = testing::load_error(write_config("typo", cfg(", \"optimiser\": {}")));
  REQUIRE(e.find("optimiser") != std::string::npos);
  REQUIRE(e.find("optimizer") != std::string::npos);  // did you mean
  e = testing::load_error(write_config("stage", cfg(", \"stages\": {\"boxes\": {\"steps\": 3}}")));
  REQUIRE(e.find("/stages/boxes") != std::string::npos);
  e = testing::load_error(write_config("lr", cfg(", \"optimizer\": {\"lr\": -1}")));
  REQUIRE(e.find("/optimizer/lr") != std::string::npos);
  e = testing::load_error(write_config("room", "{\"room_type\": \"livingroom\", \"model\": \"" + model + "\"}"));
  REQUIRE(e.find("bedroom") != std::string::npos);
  e = testing::load_error(write_config("time", cfg(", \"diffusion\": {\"time_input\": \"seconds\"}")));
  REQUIRE(e.find("seconds") != std::string::npos);
  e = testing::load_error(write_config("restart", cfg(", \"stages\": {\"vae\": {\"steps\": 100, \"cosine_restart_at\": 100}}")));
  REQUIRE(e.find("/stages/vae/cosine_restart_at") != std::string::npos);
  const std::string cosine = ", \"lr_schedule\": {\"shape\": \"cosine\", \"warmup_steps\": 100}";
  const TrainConfig warm = load_train_config(write_config(
      "restart_ok", cfg(cosine + ", \"stages\": {\"vae\": {\"steps\": 300, \"cosine_restart_at\": 200}}")));
  CHECK(warm.stages.at("vae").cosine_restarts == std::vector<int64_t>{200});
  const TrainConfig twice = load_train_config(write_config(
      "restarts_ok", cfg(cosine + ", \"stages\": {\"vae\": {\"steps\": 300, \"cosine_restart_at\": [150, 200]}}")));
  CHECK(twice.stages.at("vae").cosine_restarts == std::vector<int64_t>{150, 200});
  CHECK(train_config_to_json(twice)["stages"]["vae"]["cosine_restart_at"] == nlohmann::json::array({150, 200}));
  // Out of order: the error points at the entry.
  e = testing::load_error(write_config(
      "restarts_order", cfg(cosine + ", \"stages\": {\"vae\": {\"steps\": 300, \"cosine_restart_at\": [200, 150]}}")));
  REQUIRE(e.find("/stages/vae/cosine_restart_at/1") != std::string::npos);
  REQUIRE(e.find("increasing") != std::string::npos);
  e = testing::load_error(write_config(
      "restarts_zero", cfg(cosine + ", \"stages\": {\"vae\": {\"steps\": 300, \"cosine_restart_at\": [0]}}")));
  REQUIRE(e.find("/stages/vae/cosine_restart_at/0") != std::string::npos);
  // Sampled validation: sample_every a positive integer, keep_best a metric some stage logs.
  for (const char* bad : {"0", "-5", "2.5", "\"often\""}) {
    INFO(bad);
    e = testing::load_error(write_config("sample_every", cfg(std::string(", \"logging\": {\"sample_every\": ") + bad + "}")));
    REQUIRE(e.find("/logging/sample_every") != std::string::npos);
    REQUIRE(e.find("positive integer") != std::string::npos);
  }
  e = testing::load_error(write_config("keep_best", cfg(", \"logging\": {\"keep_best\": \"r_outt\"}")));
  REQUIRE(e.find("/logging/keep_best") != std::string::npos);
  REQUIRE(e.find("r_outt") != std::string::npos);
  REQUIRE(e.find("r_out,") != std::string::npos);  // the valid names are listed
  e = testing::load_error(write_config("keep_best_stage", cfg(", \"logging\": {\"keep_best\": {\"type\": \"r_out\"}}")));
  REQUIRE(e.find("/logging/keep_best/type") != std::string::npos);
  REQUIRE(e.find("tkl") != std::string::npos);
  e = testing::load_error(write_config("sample_sampler", cfg(", \"logging\": {\"sample_sampler\": \"euler\"}")));
  REQUIRE(e.find("/logging/sample_sampler") != std::string::npos);
  const TrainConfig kb = load_train_config(write_config("keep_best_ok", cfg(", \"logging\": {\"keep_best\": \"r_out\"}")));
  CHECK(kb.keep_best_for("cotrain") == "r_out");
  CHECK(kb.keep_best_for("relation_latent") == "r_out");
  CHECK(kb.keep_best_for("type").empty());
  CHECK(kb.sample_every == 250);
  // A stage too short for its schedule fails at load, naming the stage (not inside the trainer).
  e = testing::load_error(write_config("short", cfg(cosine + ", \"stages\": {\"cotrain\": {\"steps\": 100}}")));
  REQUIRE(e.find("/stages/cotrain/steps") != std::string::npos);
  REQUIRE(e.find("warmup_steps (100)") != std::string::npos);
  e = testing::load_error(write_config("early", cfg(cosine + ", \"stages\": {\"vae\": {\"steps\": 300, \"cosine_restart_at\": 50}}")));
  REQUIRE(e.find("/stages/vae/cosine_restart_at") != std::string::npos);
  e = testing::load_error(write_config("flat", cfg(", \"stages\": {\"vae\": {\"steps\": 100, \"cosine_restart_at\": 40}}")));
  REQUIRE(e.find("\"cosine\"") != std::string::npos);
  TrainConfig ok = load_train_config(write_config("nosteps", cfg("")));
  REQUIRE_THROWS_WITH(ok.stage("type"), Catch::Contains("\"steps\""));
}

TEST_CASE("train config: a stage may predict something other than diffusion.prediction", "[train][config]") {
  const std::string model = testing::fixture("tiny_model.json");
  auto cfg = [&](const std::string& stages) {
    return "{\"room_type\": \"bedroom\", \"model\": \"" + model + "\", \"stages\": {" + stages + "}}";
  };
  const TrainConfig c = load_train_config(write_config(
      "pred_ok", cfg("\"type\": {\"steps\": 10}, \"cotrain\": {\"steps\": 10, \"prediction\": \"v\"}")));
  CHECK(c.objective_for("type").prediction == diffusion::PredictionType::Epsilon);
  CHECK(c.objective_for("cotrain").prediction == diffusion::PredictionType::V);
  CHECK(c.objective_for("relation_latent").prediction == diffusion::PredictionType::Epsilon);  // no entry
  CHECK(stage_task_options(c, "cotrain").objective.prediction == diffusion::PredictionType::V);
  CHECK(stage_task_options(c, "type").objective.prediction == diffusion::PredictionType::Epsilon);
  // The resolved config keeps it, and reads back the same.
  const nlohmann::json j = train_config_to_json(c);
  CHECK(j["stages"]["cotrain"]["prediction"] == "v");
  CHECK_FALSE(j["stages"]["type"].contains("prediction"));
  // Bad values and the vae stage (no diffusion) name the field.
  std::string e = testing::load_error(write_config("pred_bad", cfg("\"cotrain\": {\"steps\": 10, \"prediction\": \"score\"}")));
  CHECK(e.find("/stages/cotrain/prediction") != std::string::npos);
  CHECK(e.find("epsilon, x0 or v") != std::string::npos);
  e = testing::load_error(write_config("pred_type", cfg("\"cotrain\": {\"steps\": 10, \"prediction\": 1}")));
  CHECK(e.find("/stages/cotrain/prediction") != std::string::npos);
  e = testing::load_error(write_config("pred_vae", cfg("\"vae\": {\"steps\": 10, \"prediction\": \"v\"}")));
  CHECK(e.find("/stages/vae/prediction") != std::string::npos);
}
