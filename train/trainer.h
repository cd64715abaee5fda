#pragma once
// Trainer: THE training loop (STYLE B6) — every stage, the relation VAE and the
// co-training run through it. Per step: the batch of that step (TrainData),
// the task's loss, backward, gradient-norm clipping, AdamW at the scheduled
// learning rate, the EMA update, one JSON line in the log and the progress
// line. Every val_every steps the validation loss with the EMA weights; every
// checkpoint_every steps, at the end, on a stop request (Ctrl-C) and at the
// time limit an atomic checkpoint; on a non-finite loss or gradient a debug
// checkpoint and a clear stop.
//
// Files in RunOptions::dir:
//   step_XXXXXXXX.ckpt  full state (model, AdamW moments, EMA, step), the last K kept
//   model.ckpt          inference file: EMA weights as "model.*" and the header, at the end
//   log.jsonl           {"split": "train"|"val", "step", "loss", "loss_eps", ..., "lr", "grad_norm", "time_s"}
//   debug/step_XXXXXXXX.ckpt   written by the NaN guard
//
// Checkpoint header (meta): format "caslayout-train-checkpoint", task, step,
// steps, completed, seed and the seed scheme (the RNG state: every draw of step
// s is seeded from (seed, stream, s)), log_bytes, the task's header (model
// config, stage, diffusion schedule, network time convention, latent
// standardisation), RunOptions::header (normaliser bounds, vocabulary, slot
// layout) and the resolved training config.
//
// Ensures: a run resumed from the checkpoint of step k (same config, same thread
//   count) reproduces the uninterrupted run's losses from step k on bit for bit:
//   parameters, AdamW moments and EMA are restored exactly and every random draw
//   depends only on (seed, step).
//
// Data parallel (train/distributed.h, docs/distributed.md): under mpirun every
// rank runs this loop on its rows of the same global batch; gradients are summed
// over the ranks with per-term count weights, so the trajectory is the
// one-process one up to float rounding (and dropout masks); validation batches
// are dealt out over the ranks; rank 0 alone logs and writes; checkpoints are
// rank-independent.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "train/sample_metrics.h"
#include "train/task.h"
#include "train/train_config.h"
#include "train/train_data.h"

namespace caslayout::train {

struct StepRecord {
  int64_t step = 0;  // 1-based: the number of updates made including this one
  double loss = 0;
  std::vector<std::pair<std::string, double>> terms;
  double grad_norm = 0, lr = 0;
};

struct RunOptions {
  std::string dir;               // this task's output directory (created)
  int64_t steps = 0;             // total updates of the task
  std::vector<int64_t> cosine_restarts;  // nn::LrSchedule::restarts (cosine schedules only)
  int batch_size = 0;
  bool resume = false;           // continue from the newest step_*.ckpt in dir
  // Overfit check: the same batch and the same noise at every step.
  bool overfit_one_batch = false;
  std::optional<std::chrono::steady_clock::time_point> deadline;  // --max-minutes
  const std::atomic<bool>* stop = nullptr;  // set by the SIGINT handler
  std::ostream* progress = nullptr;         // nullptr: silent
  bool progress_tty = false;
  nlohmann::json header = nlohmann::json::object();  // data facts for the checkpoint header
  std::function<void(const StepRecord&)> on_step;    // after every update (tests, benchmarks)
  // Sampled validation (train/sample_metrics.h): every cfg.sample_every steps and at
  // the last step, the EMA weights are written to DIR/sample_weights.ckpt and scored;
  // one {"split": "sample"} log line each, one {"split": "sample_reference"} line per
  // run. nullptr: off. keep_best: the metric whose best score keeps DIR/best.ckpt.
  SampledValidator* sampler = nullptr;
  std::string keep_best;
};

enum class RunStatus { Completed, Interrupted, TimeLimit, NonFinite };
const char* run_status_name(RunStatus s);

struct RunResult {
  RunStatus status = RunStatus::Completed;
  int64_t step = 0;            // updates done in total (resumed ones included)
  int64_t steps_this_run = 0;
  double train_seconds = 0;    // wall time of the training steps of this process
  double it_per_s = 0;         // steps_this_run / train_seconds
  double last_loss = 0;        // the last training loss
  std::optional<double> val_loss;  // the last validation loss
  int sample_runs = 0;             // sampled validations in this run
  double sample_seconds = 0;       // their wall time (writing the weights included)
  nlohmann::json best = nullptr;   // BestTracker::to_json() at the end
  std::string checkpoint;      // the last checkpoint written (or resumed from)
  std::string message;         // for NonFinite: what happened and where the debug checkpoint is
  // Data parallel (train/distributed.h): ranks, the gradient bytes each rank
  // reduced per step and the wall time spent in collectives in this run.
  int ranks = 1;
  int64_t reduced_bytes_per_step = 0;
  double comm_seconds = 0, grad_reduce_seconds = 0;
};

class Trainer {
 public:
  Trainer(TrainTask& task, const TrainData& data, const TrainConfig& cfg, RunOptions opt);
  RunResult run();

  // The newest step_*.ckpt in dir, or "" if there is none.
  static std::string latest_checkpoint(const std::string& dir);
  // DIR/best.ckpt: the inference weights of the best sampled score (keep_best).
  static std::string best_checkpoint(const std::string& dir) { return dir + "/best.ckpt"; }

 private:
  TrainTask& task_;
  const TrainData& data_;
  const TrainConfig& cfg_;
  RunOptions opt_;
};

}  // namespace caslayout::train
