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

TEST_CASE("recipe: cotrain can start from the vae stage's weights", "[train][recipe]") {
  TrainConfig cfg = testing::tiny_config();
  for (auto& [k, s] : cfg.stages) s.steps = 4;
  cfg.val_every = 0;
  cfg.stages["cotrain"].init_vae = "vae";
  // `all` runs vae right before cotrain; single stages stay as asked.
  REQUIRE(expand_stage_argument("all", cfg) ==
          std::vector<std::string>{"type", "property", "vae", "cotrain", "relation_latent"});
  REQUIRE(expand_stage_argument("cotrain", cfg) == std::vector<std::string>{"cotrain"});
  RecipeOptions ro;
  ro.out_dir = testing::scratch_dir("recipe_init_vae");
  ro.tasks = {"cotrain"};
  REQUIRE_THROWS_WITH(run_recipe(cfg, ro), Catch::Contains("--stage vae"));
  ro.tasks = {"vae"};
  run_recipe(cfg, ro);
  // One cotrain step at learning rate 0 moves no weight: the co-trained VAE is
  // the vae stage's EMA weights (up to the EMA's rounding of equal values).
  cfg.stages["cotrain"].steps = 1;
  cfg.lr.shape = nn::LrShape::Constant;
  cfg.lr.base_lr = 0;
  cfg.adamw.lr = 0;
  ro.tasks = {"cotrain"};
  run_recipe(cfg, ro);
  CheckpointReader v(ro.out_dir + "/vae/model.ckpt"), c(ro.out_dir + "/cotrain/model.ckpt");
  for (const char* name : {"encoder.mu.weight", "decoder.heads.0.out.weight"}) {
    const Tensor a = v.read(std::string("model.vae.") + name);
    const Tensor b = c.read(std::string("model.vae.") + name);
    REQUIRE(a.numel() == b.numel());
    for (int64_t i = 0; i < a.numel(); ++i) REQUIRE(b[i] == Approx(a[i]).margin(1e-6));
  }
}
