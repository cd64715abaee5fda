// `caslayout train score`: the sampled validation of `caslayout train` (the
// monitor's validators, train/sample_metrics.h) run once on a chosen weights file,
// split, sampler and room count: compare checkpoints, samplers or step counts by the
// same layout metrics the training curves show, without training.
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "cli/args.h"
#include "cli/command.h"
#include "cli/json_out.h"
#include "core/checkpoint_io.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/timer.h"
#include "core/train_checkpoint.h"
#include "data/normalize.h"
#include "diffusion/sampler_config.h"
#include "monitor/sampled_validators.h"
#include "train/latent_probe.h"
#include "train/sample_metrics.h"
#include "train/train_config.h"
#include "train/train_data.h"

namespace caslayout::cli {
namespace {

namespace fs = std::filesystem;

// The task a trainer checkpoint belongs to.
std::string checkpoint_task(const CheckpointReader& r) {
  if (r.meta().value("format", "") != kTrainCheckpointFormat)
    throw InputError(SourceLoc{r.path(), 0, 0, "meta/format"}, "not a caslayout training checkpoint");
  return r.meta().value("task", std::string());
}

void print_scores(const char* what, const train::Scores& sc) {
  std::cout << std::left << std::setw(10) << what << std::right;
  for (const auto& [n, v] : sc) std::cout << "  " << n << " " << std::setprecision(4) << v;
  std::cout << "\n";
}

int run_score(const std::vector<std::string>& args) {
  std::string config, checkpoint, data, split = "val", sampler, run, json;
  int rooms = 0, steps = 0, seed = -1, threads = 1;
  double layout_guidance = 0;
  ArgParser p("train score",
              "Score one weights file the way `caslayout train` scores its sampled validations: layouts sampled\n"
              "on the first N rooms of a split and the metrics of its stage (docs/training.md, \"Sampled\n"
              "metrics\"), beside the same metrics of the real rooms.");
  p.option("--config", &config, "FILE", "the run's training config (required)");
  p.option("--checkpoint", &checkpoint, "FILE",
           "a stage's model.ckpt, best.ckpt or step_*.ckpt (required); its task picks the metrics");
  p.option("--data", &data, "PATH", "rooms instead of the config's data path");
  p.option("--split", &split, "NAME", "rooms to sample on (default val; test for the held-out figures)");
  p.option("--rooms", &rooms, "N", "the first N rooms of the split (default: logging.sample_rooms)");
  p.option("--sampler", &sampler, "NAME", "sampler preset (default: logging.sample_sampler)");
  p.option("--steps", &steps, "N", "sampler steps (default: logging.sample_steps)");
  p.option("--seed", &seed, "S", "sampling seed (default: logging.sample_seed)");
  p.option("--layout-guidance", &layout_guidance, "W",
           "box and cotrain: guide S4 out of walls and other objects with weight W (0 = the networks alone)");
  p.option("--run", &run, "DIR",
           "the run folder whose other stages relation_latent and box read (default: two levels above the checkpoint)");
  p.option("--threads", &threads, "N", "worker threads (default 1)");
  p.option("--json", &json, "FILE", "also write {reference, scores} as JSON (atomically)");
  p.epilog("example:\n  caslayout train score --config configs/train/bedroom_cpu.json --data /path/to/ssr3dfront/bedroom \\\n"
           "      --checkpoint runs/bedroom/cotrain/best.ckpt --split test --rooms 100");
  if (!p.parse(args)) return 0;
  if (config.empty() || checkpoint.empty())
    throw UsageError("train score: --config FILE and --checkpoint FILE are required");
  if (rooms < 0 || steps < 0) throw UsageError("train score: --rooms and --steps must not be negative");
  if (!(layout_guidance >= 0)) throw UsageError("train score: --layout-guidance expects a weight >= 0");
  set_num_threads(threads);
  train::TrainConfig cfg = train::load_train_config(config);
  if (!data.empty()) cfg.data_path = data;
  if (rooms > 0) cfg.sample_rooms = rooms;
  if (steps > 0) cfg.sample_steps = steps;
  if (seed >= 0) cfg.sample_seed = static_cast<uint64_t>(seed);
  cfg.sample_layout_guidance = layout_guidance;
  if (!sampler.empty()) {
    diffusion::sampler_preset(sampler);  // an unknown name fails here, naming it
    cfg.sample_sampler = sampler;
  }
  cfg.val_split = split;
  const CheckpointReader reader(checkpoint);
  const std::string task = checkpoint_task(reader);
  const data::Normalizer norm = train::checkpoint_normalizer(reader);
  if (train::sample_metrics_of(task).empty())
    throw InputError(SourceLoc{checkpoint, 0, 0, "meta/task"}, "no sampled metrics for task \"" + task + "\"");
  if (run.empty()) run = fs::absolute(checkpoint).parent_path().parent_path().string();

  train::TrainDataOptions dopt;
  dopt.graphs = task != "type" && task != "property";
  dopt.quiet = true;
  dopt.split_val = split;
  dopt.normalizer = &norm;  // the weights' own scaling (the probe reads scaled boxes)
  const train::TrainData td(cfg, cfg.model.denoiser.n_max, dopt, nullptr);
  const auto v = monitor::make_sampled_validator(task, cfg, td, run);
  std::cerr << "train score: " << task << " " << checkpoint << " on " << v->describe() << " (split " << split << ")\n";
  const Stopwatch sw;
  const train::Scores ref = v->reference(), sc = v->score(checkpoint);
  if (!ref.empty()) print_scores("real", ref);
  print_scores("sampled", sc);
  std::cerr << "train score: " << std::fixed << std::setprecision(2) << sw.seconds() << " s\n";
  if (!json.empty()) {
    nlohmann::json j = {{"task", task}, {"checkpoint", checkpoint}, {"split", split}, {"settings", v->describe()}};
    for (const auto& [n, x] : ref) j["reference"][n] = x;
    for (const auto& [n, x] : sc) j["scores"][n] = x;
    write_json_atomic(json, j);
  }
  return 0;
}

}  // namespace
CL_COMMAND("train score", "score one weights file by the sampled layout metrics of training (docs/training.md)",
           run_score);
}  // namespace caslayout::cli
