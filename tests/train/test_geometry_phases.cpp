// stages.<box stage>.geometry_phases: the box stage's floor and overlap weights
// change at a step, in the config, in the loss terms of the updates, and across
// a resume (the shipped bedroom cotrain's floor 3 / overlap 1 up to step 12000).
#include <catch2/catch.hpp>
#include <atomic>
#include <fstream>

#include "core/error.h"
#include "train/recipe.h"
#include "train/stage_task.h"
#include "train/trainer.h"
#include "train/vae_task.h"
#include "train_test_util.h"

using namespace caslayout;
using namespace caslayout::train;

namespace {

bool has_term(const StepRecord& r, const std::string& name) {
  for (const auto& [k, v] : r.terms)
    if (k == name) return true;
  return false;
}

// cotrain of the tiny fixture for `steps` updates in dir; the records of its updates.
std::vector<StepRecord> run_cotrain(const TrainConfig& cfg, const TrainData& data, const std::string& dir,
                                    int64_t steps, bool resume) {
  Rng init(1);
  StageTaskOptions so = stage_task_options(cfg, "cotrain");
  so.furniture = data.normalizer().furniture;
  RelationVaeTask vae(resolve_vae_config(cfg), data.vocab(), data.normalizer().elements, init);
  StageTask box(diffusion::stage_spec_by_name("box"), cfg.model, so, init);
  CoTrainTask co(vae, box, 1.0, 1.0, CotrainLatent::Mean);
  std::vector<StepRecord> out;
  RunOptions ro;
  ro.dir = dir;
  ro.steps = steps;
  ro.batch_size = cfg.batch_size;
  ro.resume = resume;
  ro.header = data_header(data, cfg);
  ro.on_step = [&](const StepRecord& r) { out.push_back(r); };
  REQUIRE(Trainer(co, data, cfg, ro).run().status == RunStatus::Completed);
  return out;
}

// A bedroom config on the tiny model with the given top-level keys after "model"
// (e.g. "\"stages\": {...}"), written to a scratch folder of that name; its path.
std::string tiny_config_file(const std::string& name, const std::string& keys) {
  const std::string path = testing::scratch_dir(name) + "/c.json";
  std::ofstream(path) << "{\"room_type\": \"bedroom\", \"model\": \"" << testing::fixture("tiny_model.json") << "\", "
                      << keys << "}";
  return path;
}

std::string config_error(const std::string& stages) {
  return testing::load_error(tiny_config_file("geometry_phases_bad", "\"stages\": {" + stages + "}"));
}

}  // namespace

TEST_CASE("geometry phases: the weights hold before their step, the losses' after it, across a resume",
          "[train][layout_penalty]") {
  testing::OneThread one;
  TrainConfig cfg = testing::tiny_config();
  cfg.floor_weight = 0.0;  // after the phase: no geometric term at all
  cfg.overlap_weight = 0.0;
  cfg.stages["cotrain"].steps = 6;
  cfg.stages["cotrain"].geometry_phases = {GeometryPhase{3, 1.0, 2.0, 0.0, std::nullopt}};
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr);
  const std::string dir = testing::scratch_dir("geometry_phases");
  std::vector<StepRecord> first = run_cotrain(cfg, data, dir, 2, false);
  std::vector<StepRecord> rest = run_cotrain(cfg, data, dir, 6, true);
  REQUIRE(first.size() == 2);
  REQUIRE(rest.size() == 4);
  first.insert(first.end(), rest.begin(), rest.end());
  for (const StepRecord& r : first) {
    INFO("update " << r.step);  // r.step counts updates: update k ran at trainer step k - 1
    const bool in_phase = r.step - 1 < 3;
    CHECK(has_term(r, "loss_floor") == in_phase);
    CHECK(has_term(r, "loss_overlap") == in_phase);
  }
  // The checkpoint header records the phases, so a box stage says how it was trained.
  CheckpointReader ck(dir + "/model.ckpt");
  const auto& ph = ck.meta()["task_header"]["box"]["losses"]["geometry_phases"];
  REQUIRE(ph.size() == 1);
  CHECK(ph[0]["until_step"] == 3);
  CHECK(ph[0]["overlap_weight"] == 2.0);
}

TEST_CASE("geometry phases: the config reads them and bad ones name the field", "[train][config]") {
  const TrainConfig c = load_train_config(tiny_config_file(
      "geometry_phases_ok", "\"stages\": {\"cotrain\": {\"steps\": 100, \"geometry_phases\": "
                            "[{\"until_step\": 10, \"floor_weight\": 3, \"overlap_weight\": 1}, {\"until_step\": 50}]}}"));
  const auto& g = c.stage("cotrain").geometry_phases;
  REQUIRE(g.size() == 2);
  CHECK(g[0].until_step == 10);
  CHECK(g[0].floor_weight == 3.0);
  CHECK(g[1].overlap_weight == 0.0);
  CHECK(stage_task_options(c, "cotrain").geometry_phases.size() == 2);
  CHECK(train_config_to_json(c)["stages"]["cotrain"]["geometry_phases"][1]["until_step"] == 50);

  std::string e = config_error("\"type\": {\"steps\": 10, \"geometry_phases\": []}");
  CHECK(e.find("/stages/type/geometry_phases") != std::string::npos);
  e = config_error("\"cotrain\": {\"steps\": 10, \"geometry_phases\": [{\"until_step\": 10}]}");
  CHECK(e.find("/stages/cotrain/geometry_phases/0/until_step") != std::string::npos);
  e = config_error("\"cotrain\": {\"steps\": 10, \"geometry_phases\": [{\"until_step\": 5}, {\"until_step\": 5}]}");
  CHECK(e.find("above the previous phase") != std::string::npos);
  e = config_error("\"cotrain\": {\"steps\": 10, \"geometry_phases\": [{\"floor_weight\": 1}]}");
  CHECK(e.find("until_step") != std::string::npos);
  e = config_error("\"cotrain\": {\"steps\": 10, \"geometry_phases\": {\"until_step\": 5}}");
  CHECK(e.find("expected a list") != std::string::npos);
}

TEST_CASE("geometry phases: a phase's t_power draws the training index, the stage's holds after it", "[train][config]") {
  testing::OneThread one;
  TrainConfig cfg = testing::tiny_config();
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr);
  const TrainBatch batch = data.train_batch(0, 4);
  // Three tasks with the same weights: the run's law p = 100 (t near 0), p = 1, and p = 1 with
  // a phase of p = 100 up to step 5. One loss each on the same batch and the same draws.
  auto loss_at = [&](StageTaskOptions so, int64_t step) {
    Rng init(3);
    StageTask task(diffusion::stage_spec_by_name("type"), cfg.model, so, init);
    task.set_training(false);  // no dropout: the loss depends on the weights and draws only
    task.begin_step(step);
    diffusion::SeededRandom noise(7);
    Rng rng(8);
    return task.loss(batch, TaskRandom{noise, rng}).total.value()[0];
  };
  StageTaskOptions plain = stage_task_options(cfg, "type");
  plain.objective.t_power = 1.0;
  StageTaskOptions low = plain;
  low.objective.t_power = 100.0;
  StageTaskOptions phased = plain;
  GeometryPhase g{5, 0.0, 0.0, 0.0, 100.0};
  phased.geometry_phases = {g};
  const float l_plain = loss_at(plain, 0), l_low = loss_at(low, 0);
  REQUIRE(l_plain != Approx(l_low).epsilon(1e-4));  // the law matters on this batch
  CHECK(loss_at(phased, 0) == l_low);
  CHECK(loss_at(phased, 4) == l_low);
  CHECK(loss_at(phased, 5) == l_plain);

  // Read from a config (the run's p, a stage's own p, a phase's p) and written back into the
  // resolved config; bad values name the field.
  const TrainConfig c = load_train_config(tiny_config_file(
      "geometry_phases_tp", "\"diffusion\": {\"t_power\": 2}, \"stages\": {\"type\": {\"steps\": 100}, "
                            "\"cotrain\": {\"steps\": 100, \"t_power\": 3, \"geometry_phases\": "
                            "[{\"until_step\": 10, \"t_power\": 1}, {\"until_step\": 50}]}}"));
  const auto& ph = c.stage("cotrain").geometry_phases;
  REQUIRE(ph.size() == 2);
  CHECK(ph[0].t_power == 1.0);
  CHECK_FALSE(ph[1].t_power.has_value());
  const auto j = train_config_to_json(c)["stages"]["cotrain"]["geometry_phases"];
  CHECK(j[0]["t_power"] == 1.0);
  CHECK_FALSE(j[1].contains("t_power"));
  CHECK(c.objective_for("type").t_power == 2.0);
  CHECK(c.objective_for("cotrain").t_power == 3.0);
  CHECK(stage_task_options(c, "cotrain").objective.t_power == 3.0);
  CHECK(train_config_to_json(c)["stages"]["cotrain"]["t_power"] == 3.0);
  CHECK_FALSE(train_config_to_json(c)["stages"]["type"].contains("t_power"));
  std::string e =
      config_error("\"cotrain\": {\"steps\": 10, \"geometry_phases\": [{\"until_step\": 5, \"t_power\": 0.5}]}");
  CHECK(e.find("/stages/cotrain/geometry_phases/0/t_power") != std::string::npos);
  e = config_error("\"cotrain\": {\"steps\": 10, \"t_power\": 101}");
  CHECK(e.find("/stages/cotrain/t_power") != std::string::npos);
  e = config_error("\"vae\": {\"steps\": 10, \"t_power\": 2}");
  CHECK(e.find("/stages/vae/t_power") != std::string::npos);
}
