// `caslayout train probe-latents`: does a co-trained box stage read its relation
// latents? Compares its x0 error at fixed timesteps with the true posterior means,
// posterior samples, zeros and latents moved to the wrong node (train/latent_probe.h).
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/args.h"
#include "cli/command.h"
#include "cli/json_out.h"
#include "core/error.h"
#include "core/parallel.h"
#include "train/latent_probe.h"
#include "train/train_config.h"

namespace caslayout::cli {
namespace {

int run_probe(const std::vector<std::string>& args) {
  std::string config, checkpoint, data, split = "test", timesteps = "50,200,500,800", json;
  int rooms = 0, threads = 1, batch = 32;
  bool augment = false;
  ArgParser p("train probe-latents",
              "Measure how much a co-trained box stage uses its relation latents: x0 error of translation and\n"
              "rotation at fixed timesteps with the true latents (mean), posterior samples, zeros, and latents\n"
              "shifted to another node of the room; also the posterior sigma and a slot-alignment check.");
  p.option("--config", &config, "FILE", "the run's training config (required)");
  p.option("--checkpoint", &checkpoint, "FILE", "the run's cotrain/model.ckpt (required)");
  p.option("--data", &data, "PATH", "rooms instead of the config's data path");
  p.option("--split", &split, "NAME", "split to probe (default test)");
  p.option("--timesteps", &timesteps, "LIST", "comma-separated training indices (default 50,200,500,800)");
  p.option("--rooms", &rooms, "N", "at most N rooms (0 = all)");
  p.option("--batch", &batch, "N", "rooms per batch (default 32)");
  p.flag("--augment", &augment, "rotate and permute slots as in training");
  p.option("--threads", &threads, "N", "worker threads (default 1)");
  p.option("--json", &json, "FILE", "also write the report as JSON");
  p.epilog("example:\n  caslayout train probe-latents --config configs/train/bedroom_cpu.json \\\n"
           "      --checkpoint models/bedroom/cotrain/model.ckpt --data ssr3dfront/bedroom --split test");
  if (!p.parse(args)) return 0;
  if (config.empty() || checkpoint.empty())
    throw UsageError("train probe-latents: --config FILE and --checkpoint FILE are required");
  set_num_threads(threads);
  train::TrainConfig cfg = train::load_train_config(config);
  if (!data.empty()) cfg.data_path = data;
  train::LatentProbeOptions opt;
  opt.split = split;
  opt.max_rooms = rooms;
  opt.batch_size = batch;
  opt.augment = augment;
  opt.timesteps.clear();
  for (int64_t t : parse_int_list(timesteps, "train probe-latents", "--timesteps", 0))
    opt.timesteps.push_back(static_cast<int>(t));
  train::LatentProbeReport rep = train::probe_latent_use(cfg, checkpoint, opt);
  std::cout << "rooms " << rep.rooms << ", furniture slots " << rep.furniture_slots << ", misplaced latents "
            << rep.misplaced_nodes << "\n"
            << std::fixed << std::setprecision(4) << "posterior: mean sigma " << rep.mean_sigma << ", spread of mu "
            << rep.mu_spread << ", rms of mu " << rep.mu_rms << "\n";
  std::cout << "translation x0 error (rotation x0 error) per latent input\n" << std::setw(6) << "t";
  for (const auto& m : rep.modes) std::cout << std::setw(20) << m;
  std::cout << "\n";
  for (const auto& r : rep.rows) {
    std::cout << std::setw(6) << r.t;
    for (size_t m = 0; m < rep.modes.size(); ++m) {
      std::ostringstream cell;
      cell << std::fixed << std::setprecision(4) << r.translation[m] << " (" << r.rotation[m] << ")";
      std::cout << std::setw(20) << cell.str();
    }
    std::cout << "\n";
  }
  if (!json.empty()) write_json_atomic(json, rep.to_json());
  return 0;
}

}  // namespace
CL_COMMAND("train probe-latents", "how much a co-trained box stage uses its relation latents (issue #8)", run_probe);
}  // namespace caslayout::cli
