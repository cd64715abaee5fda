#pragma once
// The training recipe (docs/design/cascade.md §5, §7): builds the task of each requested
// stage and runs it through the one Trainer, in order, each in OUT/<task>/.
// `all` = type, property, cotrain (relation VAE + box, 1 : 1), relation_latent;
// relation_latent reads the latents of the frozen encoder saved by cotrain in
// OUT/cotrain/model.ckpt (EMA weights; OUT/vae/model.ckpt if there is none); the
// no-co-training ablation trains "vae", then "box" on OUT/vae/model.ckpt.
#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "train/train_config.h"
#include "train/train_data.h"
#include "train/trainer.h"

namespace caslayout::train {

struct RecipeOptions {
  std::string out_dir;
  std::vector<std::string> tasks;  // in order; known_task_names()
  bool resume = false;
  bool overfit_one_batch = false;
  std::optional<std::chrono::steady_clock::time_point> deadline;
  const std::atomic<bool>* stop = nullptr;
  std::ostream* progress = nullptr;
  bool progress_tty = false;
  // Sampled validation (train/sample_metrics.h): builds the validator of a task, or
  // returns nullptr for none. Called once per task, after its data are loaded; the
  // trainer calls it only when cfg.sample_metrics is on. Empty: no sampled metrics.
  std::function<std::unique_ptr<SampledValidator>(const std::string& task, const TrainData& data,
                                                  const std::string& out_dir)>
      make_sampler;
};

struct TaskSummary {
  std::string task;
  RunResult result;
  double wall_seconds = 0;  // the whole task: setup, training, validation, checkpoints
  int64_t parameters = 0;
};

// "all" -> recipe_task_names(); a known name -> itself; else InputError listing the names.
std::vector<std::string> expand_stage_argument(const std::string& stage);
// The same, with "vae" run before "cotrain" in `all` when the config's cotrain
// starts from the vae stage's weights (StageRun::init_vae).
std::vector<std::string> expand_stage_argument(const std::string& stage, const TrainConfig& cfg);

// The data facts every checkpoint header carries (normaliser bounds, vocabulary,
// slot layout, mask camera).
nlohmann::json data_header(const TrainData& data, const TrainConfig& cfg);

// Runs the tasks in order; stops after the first that does not complete.
std::vector<TaskSummary> run_recipe(const TrainConfig& cfg, const RecipeOptions& opt);

}  // namespace caslayout::train
