// The recipe behind `caslayout train --stage all`: stages in order, each in its
// own directory, relation_latent on the co-trained encoder's standardised latents.
#include <catch2/catch.hpp>
#include <filesystem>

#include "core/checkpoint_io.h"
#include "core/error.h"
#include "train/recipe.h"
#include "train_test_util.h"

using namespace caslayout;
using namespace caslayout::train;

TEST_CASE("recipe: all stages in order; relation_latent reads the co-trained VAE", "[train][recipe]") {
  TrainConfig cfg = testing::tiny_config();
  for (auto& [k, s] : cfg.stages) s.steps = 6;
  cfg.val_every = 3;
  RecipeOptions ro;
  ro.out_dir = testing::scratch_dir("recipe");
  // relation_latent before cotrain has no VAE to read from.
  ro.tasks = {"relation_latent"};
  REQUIRE_THROWS_WITH(run_recipe(cfg, ro), Catch::Contains("--stage cotrain"));
  ro.tasks = {"box"};
  REQUIRE_THROWS_WITH(run_recipe(cfg, ro), Catch::Contains("--stage vae"));
  ro.tasks = expand_stage_argument("all");
  auto sums = run_recipe(cfg, ro);
  REQUIRE(sums.size() == 4);
  std::vector<std::string> order;
  for (const auto& s : sums) {
    order.push_back(s.task);
    REQUIRE(s.result.status == RunStatus::Completed);
    REQUIRE(s.result.step == 6);
    REQUIRE(std::filesystem::exists(ro.out_dir + "/" + s.task + "/model.ckpt"));
  }
  REQUIRE(order == std::vector<std::string>{"type", "property", "cotrain", "relation_latent"});
  CheckpointReader co(ro.out_dir + "/cotrain/model.ckpt");
  REQUIRE(co.find("model.vae.encoder.mu.weight") != nullptr);
  REQUIRE(co.meta()["task_header"]["box"]["stage"] == "box");
  CheckpointReader s3(ro.out_dir + "/relation_latent/model.ckpt");
  const auto& rl = s3.meta()["task_header"]["rel_latent"];
  REQUIRE(rl["vae_checkpoint"] == ro.out_dir + "/cotrain/model.ckpt");
  REQUIRE(rl["standardised"] == true);
  REQUIRE(rl["std"].size() == 32);
  REQUIRE(rl["fitted_nodes"].get<int64_t>() > 100);
  for (const auto& s : rl["std"]) REQUIRE(s.get<double>() > 0);
  // Resuming the finished recipe does nothing and says so through the results.
  ro.resume = true;
  auto again = run_recipe(cfg, ro);
  for (const auto& s : again) REQUIRE(s.result.steps_this_run == 0);
}
