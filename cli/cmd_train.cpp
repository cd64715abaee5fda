// `caslayout train`: runs the training recipe of a config (train/recipe.h)
// through the one Trainer, with a live progress line, checkpoints, Ctrl-C
// handling (the SIGINT handler only sets a flag; the loop checkpoints and
// returns) and exact --resume.
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/args.h"
#include "cli/command.h"
#include <omp.h>

#include "core/error.h"
#include "core/parallel.h"
#include "monitor/sampled_validators.h"
#include "train/distributed.h"
#include "train/export_models.h"
#include "train/progress.h"
#include "train/recipe.h"
#include "train/train_config.h"

namespace caslayout::cli {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<int64_t> g_first_signal_ns{0};

int64_t monotonic_ns() {  // clock_gettime is async-signal-safe (POSIX), std::chrono is not promised to be
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

extern "C" void on_sigint(int) {
  // A second Ctrl-C while the checkpoint is being written kills the process the
  // default way (the checkpoint write is atomic, so nothing is left half-written).
  // Signals within a second of the first count as one: `pkill -f` hitting both
  // timeout(1) and this process, or Ctrl-C reaching the whole process group while
  // timeout forwards its own copy, deliver two at once, and the user asked to stop
  // once, with a checkpoint.
  const int64_t now = monotonic_ns();
  if (!g_stop.exchange(true)) {
    g_first_signal_ns = now;
    return;
  }
  if (now - g_first_signal_ns.load() >= 1000000000) std::_Exit(130);
}

std::string default_out(const std::string& config) {
  return "runs/" + std::filesystem::path(config).stem().string();
}

// The recipe with Ctrl-C / SIGTERM (and SIGUSR1 under mpirun) turned into a stop
// with a checkpoint; an error on one rank of a data-parallel job ends the job.
std::vector<train::TaskSummary> run_recipe_with_signals(const train::TrainConfig& cfg, const train::RecipeOptions& ro,
                                                        train::Communicator& comm) {
  auto prev = std::signal(SIGINT, on_sigint);
  // SIGTERM (kill, timeout(1), a scheduler's time limit) stops at the next step
  // with a checkpoint, like Ctrl-C. Under mpirun, Ctrl-C kills the job; mpirun
  // forwards SIGUSR1, which does the same.
  auto prev_term = std::signal(SIGTERM, on_sigint);
  if (comm.distributed()) std::signal(SIGUSR1, on_sigint);
  std::vector<train::TaskSummary> sums;
  try {
    sums = train::run_recipe(cfg, ro);
  } catch (const std::exception& e) {
    std::signal(SIGINT, prev);
    std::signal(SIGTERM, prev_term);
    if (!comm.distributed()) throw;
    // An error on one rank must end the job: the others would wait in a collective forever.
    std::cerr << "error (rank " << comm.rank() << " of " << comm.size() << "): " << e.what() << "\n";
    comm.abort(dynamic_cast<const InputError*>(&e) ? 2 : 3);
  }
  std::signal(SIGINT, prev);
  std::signal(SIGTERM, prev_term);
  return sums;
}

// One line per stage (rank 0); the exit code: 130 when interrupted, 1 on a non-finite loss.
int print_summary(const std::vector<train::TaskSummary>& sums, const train::RecipeOptions& ro,
                  const train::Communicator& comm) {
  const bool lead = comm.rank() == 0;
  if (lead)
    std::cerr << "\nsummary (" << ro.out_dir << ", " << num_threads() << " threads"
              << (comm.distributed() ? " x " + std::to_string(comm.size()) + " ranks" : "") << "):\n";
  int code = 0;
  for (const auto& s : sums) {
    const auto& r = s.result;
    if (r.status == train::RunStatus::Interrupted) code = 130;
    if (r.status == train::RunStatus::NonFinite) code = 1;
    if (!lead) continue;
    std::ostringstream val;
    if (r.val_loss) val << std::setprecision(4) << *r.val_loss;
    else val << "-";
    std::cerr << "  " << std::left << std::setw(16) << s.task << std::right << " " << train::run_status_name(r.status)
              << "  step " << r.step << "  train loss " << std::setprecision(4) << r.last_loss << "  val loss "
              << val.str() << "  " << std::fixed << std::setprecision(2) << r.it_per_s << " it/s  wall "
              << train::format_duration(s.wall_seconds) << std::defaultfloat << "\n";
    if (r.status == train::RunStatus::NonFinite) std::cerr << "error: " << r.message << "\n";
    if (r.status == train::RunStatus::TimeLimit)
      std::cerr << "  time limit reached; continue with --resume\n";
  }
  return code;
}

int run_train(const std::vector<std::string>& args) {
  std::string config, stage = "all", out, data, featcodes;
  bool resume = false, overfit = false;
  double max_minutes = 0;
  // One thread by default: on the shared 2-core machine two OpenMP threads ran 1.2x
  // (passive waiting) to 20x (default spinning) slower than one (docs/training.md).
  int threads = 1;
  double bucket_mb = 8;
  ArgParser p("train", "Train the CasLayout stages, the relation VAE and their co-training from a config.");
  p.option("--config", &config, "FILE", "training config, e.g. configs/train/bedroom_cpu.json (required)");
  p.option("--stage", &stage, "NAME",
           "all (type, property, cotrain, relation_latent, in order) or one of type, property, cotrain, "
           "relation_latent, box, vae");
  p.flag("--resume", &resume, "continue from the newest checkpoint of each stage in --out (exactly)");
  p.option("--out", &out, "DIR", "output directory, one subdirectory per stage (default: runs/<config name>)");
  p.option("--max-minutes", &max_minutes, "M", "stop (with a checkpoint) after M minutes of wall time");
  p.option("--threads", &threads, "N", "worker threads, 0 = all cores (more than one pays only on an idle machine; docs/training.md)");
  p.option("--data", &data, "PATH", "rooms to train on instead of the config's data path");
  p.option("--featcodes", &featcodes, "FILE",
           "feature-code table (`caslayout data featcodes`) instead of the config's data.featcodes; none = no codes");
  p.option("--bucket-mb", &bucket_mb, "MB",
           "under mpirun: gradient allreduce bucket size in MiB (default 8; docs/distributed.md)");
  p.flag("--overfit-batch", &overfit, "sanity check: the same batch and noise at every step (loss must fall)");
  p.epilog(
      "Writes OUT/<stage>/{step_*.ckpt, model.ckpt, log.jsonl}. Ctrl-C or SIGTERM checkpoints and exits (status 130);\n"
      "rerun with --resume to continue. See docs/training.md.\n\n"
      "Data parallel: mpirun -np N caslayout train ... splits every batch over N ranks (rank 0 logs and\n"
      "writes; resume on any N; docs/distributed.md).\n\n"
      "example:\n  caslayout train --config configs/train/bedroom_cpu.json --stage type --max-minutes 10");
  if (!p.parse(args)) return 0;
  if (config.empty()) throw UsageError("train: --config FILE is required");
  if (max_minutes < 0) throw UsageError("train: --max-minutes expects a positive number of minutes");
  if (threads < 0) throw UsageError("train: --threads expects a positive count");
  if (!(bucket_mb > 0)) throw UsageError("train: --bucket-mb expects a positive size");
  // MPI only when an MPI launcher started us (docs/distributed.md); else one process.
  train::Communicator& comm = train::Communicator::init_world();
  comm.set_bucket_bytes(static_cast<size_t>(bucket_mb * 1048576.0));
  const bool lead = comm.rank() == 0;
  set_num_threads(threads > 0 ? threads : omp_get_num_procs());

  train::TrainConfig cfg = train::load_train_config(config);
  if (!data.empty()) cfg.data_path = data;
  if (!featcodes.empty()) cfg.featcodes_path = featcodes == "none" ? "" : featcodes;
  if (!data.empty() || !featcodes.empty()) cfg.resolved = train::train_config_to_json(cfg);
  train::RecipeOptions ro;
  ro.tasks = train::expand_stage_argument(stage, cfg);
  for (const auto& t : ro.tasks) cfg.stage(t);  // every requested stage has steps, before anything runs
  ro.out_dir = out.empty() ? default_out(config) : out;
  ro.resume = resume;
  ro.overfit_one_batch = overfit;
  if (max_minutes > 0)
    ro.deadline = std::chrono::steady_clock::now() +
                  std::chrono::milliseconds(static_cast<int64_t>(max_minutes * 60000.0));
  g_stop = false;
  ro.stop = &g_stop;
  ro.progress = lead ? &std::cerr : nullptr;  // rank 0 speaks for the job
  ro.progress_tty = isatty(STDERR_FILENO);
  ro.make_sampler = [&cfg](const std::string& task, const train::TrainData& d, const std::string& out_dir) {
    return monitor::make_sampled_validator(task, cfg, d, out_dir);
  };
  std::filesystem::create_directories(ro.out_dir);
  const std::vector<train::TaskSummary> sums = run_recipe_with_signals(cfg, ro, comm);
  return print_summary(sums, ro, comm);
}

int run_export(const std::vector<std::string>& args) {
  std::string from, to, which = "last";
  bool f32 = false;
  ArgParser p("train export",
              "Copy the inference files (<stage>/model.ckpt) of a training run into a model-set folder, with\n"
              "half-precision tensors unless --f32 (the headers are kept, so the copy loads like the original).\n"
              "A vae run next to a cotrain run is left out: it only warm-started the co-trained VAE.");
  p.option("--from", &from, "DIR", "a `caslayout train --out` directory (required)");
  p.option("--to", &to, "DIR", "model-set folder to write, e.g. models/bedroom (required)");
  p.flag("--f32", &f32, "keep float32 tensors");
  p.option("--which", &which, "best|last",
           "last (default): each stage's finished weights (model.ckpt); best: the weights of the best sampled score "
           "where the stage kept one (best.ckpt, logging.keep_best), model.ckpt elsewhere");
  p.epilog("examples:\n  caslayout train export --from runs/bedroom_cpu --to models/bedroom\n"
           "  caslayout train export --from runs/bedroom_cpu --to models/bedroom --which best");
  if (!p.parse(args)) return 0;
  if (from.empty() || to.empty()) throw UsageError("train export: --from DIR and --to DIR are required");
  size_t total = 0;
  for (const auto& f : train::export_model_set(from, to, !f32, train::parse_export_which(which))) {
    total += f.bytes;
    if (f.best.is_object())
      std::cerr << "  " << std::left << std::setw(16) << f.task << std::right << " best " << f.best.value("metric", "")
                << " " << f.best.value("value", 0.0) << " at step " << f.best.value("step", int64_t{0}) << " ("
                << f.source << ")\n";
    std::cerr << "  " << std::left << std::setw(16) << f.task << std::right << " " << f.tensors << " tensors, "
              << std::fixed << std::setprecision(2) << f.bytes / 1048576.0 << " MiB, max |error| "
              << std::scientific << std::setprecision(2) << f.max_abs_error << std::defaultfloat << " -> " << f.path
              << "\n";
  }
  std::cerr << "model set: " << std::fixed << std::setprecision(2) << total / 1048576.0 << " MiB in " << to << "\n";
  return 0;
}

}  // namespace
CL_COMMAND("train export", "copy a run's inference files into a model-set folder (half precision)", run_export);
CL_COMMAND("train", "train the stage networks, the relation VAE and their co-training (docs/training.md)", run_train);
}  // namespace caslayout::cli
