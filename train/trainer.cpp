#include "train/trainer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <type_traits>

#include "core/checkpoint_io.h"
#include "core/error.h"
#include "core/timer.h"
#include "core/train_checkpoint.h"
#include "diffusion/sampler_random.h"
#include "nn/adamw.h"
#include "nn/ema.h"
#include "nn/lr_schedule.h"
#include "nn/param_buffer.h"
#include "train/distributed.h"
#include "train/progress.h"
#include "train/seeds.h"

namespace caslayout::train {

namespace fs = std::filesystem;

const char* run_status_name(RunStatus s) {
  switch (s) {
    case RunStatus::Completed: return "completed";
    case RunStatus::Interrupted: return "interrupted";
    case RunStatus::TimeLimit: return "time_limit";
    case RunStatus::NonFinite: return "non_finite";
  }
  return "?";
}

namespace {

std::string step_name(int64_t step) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "step_%08lld.ckpt", static_cast<long long>(step));
  return buf;
}

// Steps of the step_*.ckpt files in dir, ascending.
std::vector<std::pair<int64_t, std::string>> step_files(const std::string& dir) {
  std::vector<std::pair<int64_t, std::string>> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::string n = e.path().filename().string();
    long long s = 0;
    char tail[8] = {0};
    if (n.size() == 18 && std::sscanf(n.c_str(), "step_%8lld.%4s", &s, tail) == 2 && std::string(tail) == "ckpt")
      out.emplace_back(s, e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The EMA weights in the live tensors for as long as it lives (a save, a sampled
// validation), swapped back on every exit path.
class EmaWeightsIn {
 public:
  explicit EmaWeightsIn(nn::Ema& ema) : ema_(ema) { ema_.swap(); }
  ~EmaWeightsIn() { ema_.swap(); }
  EmaWeightsIn(const EmaWeightsIn&) = delete;
  EmaWeightsIn& operator=(const EmaWeightsIn&) = delete;

 private:
  nn::Ema& ema_;
};

std::vector<std::pair<std::string, double>> values(const LossTerms& lt) {
  std::vector<std::pair<std::string, double>> v;
  for (const auto& [n, var] : lt.terms) v.emplace_back(n, var.value()[0]);
  return v;
}

}  // namespace

std::string Trainer::latest_checkpoint(const std::string& dir) {
  auto f = step_files(dir);
  return f.empty() ? "" : f.back().second;
}

Trainer::Trainer(TrainTask& task, const TrainData& data, const TrainConfig& cfg, RunOptions opt)
    : task_(task), data_(data), cfg_(cfg), opt_(std::move(opt)) {
  CL_CHECK(!opt_.dir.empty() && opt_.steps > 0 && opt_.batch_size > 0, "Trainer: dir, steps and batch_size required");
}

namespace {

// The task's training mode off for as long as it lives (validation), back on at every exit path.
class EvalMode {
 public:
  explicit EvalMode(TrainTask& task) : task_(task) { task_.set_training(false); }
  ~EvalMode() { task_.set_training(true); }
  EvalMode(const EvalMode&) = delete;
  EvalMode& operator=(const EvalMode&) = delete;

 private:
  TrainTask& task_;
};

// The header fields a resume reads back (TrainRun::header writes them). A field of
// the wrong type is bad input naming it; a missing one takes the value of a fresh run.
struct ResumePoint {
  std::string task;
  uint64_t seed = 0;
  int64_t step = 0, log_bytes = -1;
  bool completed = false, reference_logged = false;
  nlohmann::json best;  // null when absent
};

template <typename T>
T header_field(const nlohmann::json& m, const char* key, T dflt, const std::string& file) {
  if (!m.contains(key)) return dflt;
  const nlohmann::json& v = m.at(key);
  bool ok = false;
  const char* expected = "";
  if constexpr (std::is_same_v<T, std::string>) ok = v.is_string(), expected = "a string";
  else if constexpr (std::is_same_v<T, bool>) ok = v.is_boolean(), expected = "true or false";
  else if constexpr (std::is_unsigned_v<T>) ok = v.is_number_unsigned(), expected = "a whole number >= 0";
  else ok = v.is_number_integer(), expected = "a whole number";
  if (!ok)
    throw InputError(SourceLoc{file, 0, 0, std::string("meta/") + key},
                     std::string("expected ") + expected + ", found " + v.type_name() + " " + v.dump());
  return v.get<T>();
}

ResumePoint read_resume_point(const nlohmann::json& m, const std::string& file) {
  if (!m.is_object() || header_field<std::string>(m, "format", "", file) != kTrainCheckpointFormat)
    throw InputError(SourceLoc{file, 0, 0, "meta/format"}, "not a caslayout training checkpoint");
  ResumePoint rp;
  rp.task = header_field<std::string>(m, "task", "", file);
  rp.seed = header_field<uint64_t>(m, "seed", 0, file);
  rp.step = header_field<int64_t>(m, "step", 0, file);
  rp.log_bytes = header_field<int64_t>(m, "log_bytes", -1, file);
  rp.completed = header_field<bool>(m, "completed", false, file);
  rp.reference_logged = header_field<bool>(m, "sample_reference_logged", false, file);
  if (m.contains("best")) rp.best = m.at("best");
  return rp;
}

// What a checkpoint holds: the full state to resume from, or the inference file
// (the EMA weights as the model, no optimiser state).
enum class CheckpointContents { Full, Inference };

// The loss of one step, reduced over the ranks when data parallel.
struct StepLoss {
  LossTerms lt;
  double loss = 0;
  std::vector<std::pair<std::string, double>> terms, metrics;
  std::optional<ShardLoss> shared;  // data parallel: this rank's share of the global loss
};

// One call of Trainer::run: the optimiser state, the log and the counters of the
// run as members, each step of the loop a member with one job.
class TrainRun {
 public:
  TrainRun(TrainTask& task, const TrainData& data, const TrainConfig& cfg, const RunOptions& opt, Communicator& comm,
           RunResult& res);
  RunResult run();

 private:
  bool resume();  // true: the run in the directory is already complete
  void note(const std::string& s);
  void log_write(const nlohmann::json& rec);
  nlohmann::json header(bool completed) const;
  void write_checkpoint(const std::string& path, CheckpointContents what, bool completed, const nlohmann::json& extra);
  void checkpoint(bool completed);
  double validate();
  void log_scores(const char* split, const Scores& sc, double seconds);
  void log_sample_reference();
  void sample_validate();
  std::optional<RunStatus> stop_requested();
  StepLoss step_loss(const TrainBatch& batch, uint64_t draw);
  double backward(StepLoss& sl);
  RunStatus stop_non_finite(const TrainBatch& batch, const StepLoss& sl, double gnorm);
  void log_step(const StepLoss& sl, double gnorm, double cur_lr);
  std::optional<RunStatus> train_step();
  void after_step();
  RunResult finish(RunStatus s);
  bool local_stop() const { return opt_.stop && opt_.stop->load(); }
  bool local_deadline() const { return opt_.deadline && std::chrono::steady_clock::now() >= *opt_.deadline; }

  TrainTask& task_;
  const TrainData& data_;
  const TrainConfig& cfg_;
  const RunOptions& opt_;
  Communicator& comm_;
  RunResult& res_;
  const bool dist_, lead_;
  const ShardRange shard_;
  const CommStats comm0_;
  nn::ParamBuffer params_;
  nn::AdamW adamw_;
  nn::Ema ema_;
  nn::LrSchedule lr_;
  ProgressLine progress_;
  int64_t step_ = 0, log_keep_ = -1, first_ = 0;
  BestTracker best_;
  bool reference_logged_ = false;
  std::optional<JsonlLog> log_file_;
  int val_bs_ = 0, n_val_ = 0;
  SampledValidator* sampler_ = nullptr;
  Stopwatch clock_;
  double train_s_ = 0;
  std::optional<TrainBatch> fixed_;
  // Data parallel: the stop flags agreed on with the previous step's loss allreduce.
  std::optional<std::array<double, 2>> agreed_;
};

nn::LrSchedule run_schedule(const TrainConfig& cfg, const RunOptions& opt, const TrainData& data) {
  nn::LrSchedule lr = cfg.lr;
  lr.base_lr = cfg.adamw.lr;
  lr.steps_per_epoch = data.batches_per_epoch(opt.batch_size);
  if (lr.shape == nn::LrShape::Cosine && lr.total_steps == 0) lr.total_steps = opt.steps;
  // The config has checked the restarts against the schedule (check_schedule_lengths);
  // validate() only guards callers that build RunOptions themselves.
  lr.restarts = opt.cosine_restarts;
  lr.validate();
  return lr;
}

TrainRun::TrainRun(TrainTask& task, const TrainData& data, const TrainConfig& cfg, const RunOptions& opt,
                   Communicator& comm, RunResult& res)
    : task_(task),
      data_(data),
      cfg_(cfg),
      opt_(opt),
      comm_(comm),
      res_(res),
      dist_(comm.distributed()),
      lead_(comm.rank() == 0),
      shard_(shard_range(opt.batch_size, comm.rank(), comm.size())),
      comm0_(comm.stats()),
      params_(task.parameters(), cfg.decay_matrices_only ? nn::decay_matrices_only : nn::decay_all),
      adamw_(params_, cfg.adamw),
      ema_(params_, cfg.ema),
      lr_(run_schedule(cfg, opt, data)),
      progress_(opt.progress ? *opt.progress : std::cerr, task.name(), opt.steps, opt.progress_tty,
                cfg.progress_every) {
  if (!opt_.keep_best.empty()) best_ = BestTracker(opt_.keep_best, sample_metric_lower_is_better(opt_.keep_best));
}

void TrainRun::note(const std::string& s) {
  if (opt_.progress && lead_) progress_.note(s);
}

void TrainRun::log_write(const nlohmann::json& rec) {
  if (log_file_) log_file_->write(rec);
}

bool TrainRun::resume() {
  const std::string latest = Trainer::latest_checkpoint(opt_.dir);
  if (!opt_.resume && !latest.empty())
    throw InputError(SourceLoc{opt_.dir, 0, 0, ""},
                     "this directory already holds a run (" + fs::path(latest).filename().string() +
                         "); pass --resume to continue it or choose another --out");
  if (opt_.resume && latest.empty()) {
    note("nothing to resume in " + opt_.dir + ": starting at step 0");
    return false;
  }
  if (!opt_.resume) return false;
  CheckpointReader r(latest);
  const ResumePoint rp = read_resume_point(r.meta(), latest);
  if (rp.task != task_.name())
    throw InputError(SourceLoc{latest, 0, 0, "meta/task"},
                     "checkpoint of task \"" + rp.task + "\", resuming \"" + task_.name() + "\"");
  if (rp.seed != cfg_.seed)
    throw InputError(SourceLoc{latest, 0, 0, "meta/seed"},
                     "the checkpoint was trained with seed " + std::to_string(rp.seed) + ", the config says " +
                         std::to_string(cfg_.seed) + " (resuming would not be exact)");
  task_.load_model(r, "model");
  adamw_.load_state(r, "adamw");
  ema_.load_state(r, "ema");
  step_ = rp.step;
  log_keep_ = rp.log_bytes;
  if (!rp.best.is_null()) best_.restore(rp.best);
  reference_logged_ = rp.reference_logged;
  res_.checkpoint = latest;
  if (rp.completed && step_ >= opt_.steps) {
    note("already complete at step " + std::to_string(step_) + " (" + latest + ")");
    res_.step = step_;
    return true;
  }
  note("resumed from " + latest + " at step " + std::to_string(step_));
  return false;
}

// The one writer of the checkpoint header (trainer.h lists its fields).
nlohmann::json TrainRun::header(bool completed) const {
  nlohmann::json m;
  m["format"] = kTrainCheckpointFormat;
  m["task"] = task_.name();
  m["step"] = step_;
  m["steps"] = opt_.steps;
  m["completed"] = completed;
  m["seed"] = cfg_.seed;
  m["rng"] = {{"scheme", "per-step: every draw of step s seeded by derive_seed(seed, stream, s) (train/seeds.h)"},
              {"streams", {{"data_order", 1}, {"augment", 2}, {"noise", 3}, {"dropout", 4}}}};
  m["batch_size"] = opt_.batch_size;
  m["overfit_one_batch"] = opt_.overfit_one_batch;
  m["log_bytes"] = log_file_ ? log_file_->bytes() : int64_t{0};
  m["data_parallel"] = {{"ranks", comm_.size()}, {"note", "rank-independent: resume on any number of ranks"}};
  m["inference_weights"] = "ema";
  m["best"] = best_.to_json();
  m["sample_reference_logged"] = reference_logged_;
  m["task_header"] = task_.header();
  m["data"] = opt_.header;
  m["train_config"] = cfg_.resolved;
  return m;
}

// `extra` joins the header. An inference file holds the EMA weights as "model.*".
void TrainRun::write_checkpoint(const std::string& path, CheckpointContents what, bool completed,
                                const nlohmann::json& extra) {
  std::optional<EmaWeightsIn> in_ema;
  if (what == CheckpointContents::Inference) in_ema.emplace(ema_);
  CheckpointWriter w;
  w.meta() = header(completed);
  w.meta().update(extra);
  task_.save_model(w, "model");
  if (what == CheckpointContents::Full) {
    adamw_.save_state(w, "adamw");
    ema_.save_state(w, "ema");
  }
  w.write(path);
}

void TrainRun::checkpoint(bool completed) {
  const std::string path = opt_.dir + "/" + step_name(step_);
  if (dist_) {
    // The replicas apply the same reduced gradient, so their parameters must agree bit for bit.
    const double h = buffer_hash(params_.values().data(), static_cast<size_t>(params_.numel()));
    double v[2] = {h, -h};
    comm_.max(v, 2);
    CL_CHECK(v[0] == -v[1], "the ranks' parameters diverged by step ", step_, " (MPI reductions differ between ranks)");
  }
  res_.checkpoint = path;
  if (!lead_) return;
  write_checkpoint(path, CheckpointContents::Full, completed, nlohmann::json::object());
  auto files = step_files(opt_.dir);
  for (size_t i = 0; i + static_cast<size_t>(cfg_.keep_checkpoints) < files.size(); ++i)
    std::remove(files[i].second.c_str());
}

// The validation loss: EMA weights, no grad, fixed draws.
double TrainRun::validate() {
  double total = 0;
  std::vector<std::pair<std::string, double>> terms;
  {
    EmaWeightsIn in_ema(ema_);
    EvalMode eval(task_);
    NoGradGuard ng;
    task_.begin_step(step_);
    // Data parallel: whole val batches are dealt out (batch i to rank i mod N), so
    // each batch's loss is the one-process value and only the mean is reduced.
    for (int i = comm_.rank(); i < n_val_; i += comm_.size()) {
      TrainBatch b = data_.val_batch(i, val_bs_);
      diffusion::SeededRandom noise(derive_seed(cfg_.seed, SeedStream::ValNoise, static_cast<uint64_t>(i)));
      Rng rng(derive_seed(cfg_.seed, SeedStream::ValDropout, static_cast<uint64_t>(i)));
      LossTerms lt = task_.loss(b, TaskRandom{noise, rng});
      total += lt.total.value()[0] / n_val_;
      auto v = values(lt);
      if (terms.empty()) terms.assign(v.size(), {"", 0.0});
      for (size_t k = 0; k < v.size(); ++k) terms[k] = {v[k].first, terms[k].second + v[k].second / n_val_};
    }
  }
  if (dist_) {
    // Rank 0 always holds batch 0, hence the term names; ranks without a batch add zeros.
    double k = static_cast<double>(terms.size());
    comm_.max(&k, 1);
    terms.resize(static_cast<size_t>(k), {"", 0.0});
    std::vector<double> v = {total};
    for (const auto& t : terms) v.push_back(t.second);
    comm_.sum(v.data(), v.size());
    total = v[0];
    for (size_t j = 0; j < terms.size(); ++j) terms[j].second = v[1 + j];
  }
  nlohmann::json rec = {{"split", "val"}, {"step", step_}, {"loss", total}};
  std::ostringstream os;
  os << "val step " << step_ << ": loss " << total;
  for (const auto& [n, v] : terms) rec[n] = v, os << " " << n << " " << v;
  log_write(rec);
  note(os.str() + " (EMA weights, " + std::to_string(n_val_) + " batches)");
  res_.val_loss = total;
  return total;
}

void TrainRun::log_scores(const char* split, const Scores& sc, double seconds) {
  nlohmann::json rec = {{"split", split}, {"step", step_}};
  std::ostringstream os;
  os << (std::string(split) == "sample" ? "sample" : "real val rooms") << " step " << step_ << ":";
  for (const auto& [n, v] : sc) rec[n] = v, os << " " << n << " " << v;
  if (seconds >= 0) rec["seconds"] = seconds, os << " (" << static_cast<int>(seconds * 1000) << " ms)";
  log_write(rec);
  note(os.str());
}

// Once per run directory: the sampled validation's scores of the real val rooms.
void TrainRun::log_sample_reference() {
  if (!sampler_ || reference_logged_) return;
  note("sampled validation every " + std::to_string(cfg_.sample_every) + " steps: " + sampler_->describe());
  const Scores ref = sampler_->reference();
  if (!ref.empty()) log_scores("sample_reference", ref, -1);
  reference_logged_ = true;
}

// Sampled validation (train/sample_metrics.h) of the EMA weights; keeps best.ckpt.
void TrainRun::sample_validate() {
  Stopwatch sw;
  const std::string weights = opt_.dir + "/sample_weights.ckpt";
  write_checkpoint(weights, CheckpointContents::Inference, false, nlohmann::json::object());
  const Scores sc = sampler_->score(weights);
  const double secs = sw.seconds();
  res_.sample_runs += 1;
  res_.sample_seconds += secs;
  log_scores("sample", sc, secs);
  const std::string best_path = Trainer::best_checkpoint(opt_.dir);
  if (best_.offer(step_, sc)) {
    write_checkpoint(best_path, CheckpointContents::Inference, false, {{"best", best_.to_json()}});
    note("best " + best_.metric() + " so far: " + std::to_string(best_.value()) + " -> " + best_path);
  }
  std::remove(weights.c_str());
  res_.sample_seconds += sw.seconds() - secs;  // the best.ckpt write
}

// A stop request or the time limit: a checkpoint and the status to end with.
// Data parallel: one rank's signal or clock decides for all (a rank that stopped
// alone would leave the others blocked in the gradient allreduce). The flags ride
// on each step's loss allreduce; only the first step asks separately.
std::optional<RunStatus> TrainRun::stop_requested() {
  bool stop_now = local_stop(), out_of_time = local_deadline();
  if (dist_) {
    if (!agreed_) {
      agreed_ = std::array<double, 2>{stop_now ? 1.0 : 0.0, out_of_time ? 1.0 : 0.0};
      comm_.max(agreed_->data(), 2);
    }
    stop_now = (*agreed_)[0] > 0, out_of_time = (*agreed_)[1] > 0;
    agreed_.reset();
  }
  if (stop_now) {
    checkpoint(false);
    note("interrupted: checkpoint " + res_.checkpoint + " (continue with --resume)");
    return RunStatus::Interrupted;
  }
  if (out_of_time) {
    checkpoint(false);
    note("time limit reached: checkpoint " + res_.checkpoint + " (continue with --resume)");
    return RunStatus::TimeLimit;
  }
  return std::nullopt;
}

// The task's loss on this rank's rows; data parallel, the global loss from one
// small allreduce of counts and weighted terms: it gives every rank the weights
// of its share and the same NaN-guard decision.
StepLoss TrainRun::step_loss(const TrainBatch& batch, uint64_t draw) {
  diffusion::SeededRandom noise_all(derive_seed(cfg_.seed, SeedStream::Noise, draw));
  RowShardRandom noise_rows(noise_all, shard_);
  diffusion::RandomSource& noise = shard_.whole() ? static_cast<diffusion::RandomSource&>(noise_all) : noise_rows;
  Rng rng = shard_rng(derive_seed(cfg_.seed, SeedStream::Dropout, draw), shard_);
  params_.zero_grad();
  StepLoss sl;
  sl.lt = task_.loss(batch, TaskRandom{noise, rng});
  sl.loss = sl.lt.total.value()[0];
  sl.terms = values(sl.lt);
  sl.metrics = sl.lt.metrics;
  if (dist_) {
    std::vector<double> v = loss_contribution(sl.lt, shard_);
    v.push_back(local_stop() ? 1.0 : 0.0);
    v.push_back(local_deadline() ? 1.0 : 0.0);
    comm_.sum(v.data(), v.size());
    agreed_ = std::array<double, 2>{v[v.size() - 2], v[v.size() - 1]};  // for the next step's stop check
    v.resize(v.size() - 2);
    sl.shared = finish_loss(sl.lt, shard_, v);
    sl.loss = sl.shared->loss, sl.terms = sl.shared->terms, sl.metrics = sl.shared->metrics;
  }
  return sl;
}

// The gradient (reduced over the ranks), clipped; returns its norm, NaN for a non-finite loss.
double TrainRun::backward(StepLoss& sl) {
  if (!std::isfinite(sl.loss)) return std::numeric_limits<double>::quiet_NaN();
  if (!dist_) {
    sl.lt.total.backward();
  } else {
    Var obj = shard_objective(sl.lt, *sl.shared);
    if (obj.defined()) obj.backward();
    comm_.sum_buckets(params_.grads().data(), static_cast<size_t>(params_.numel()));
  }
  // On the reduced gradient: identical on every rank, so all clip alike.
  return cfg_.grad_clip > 0 ? params_.clip_grad_norm(cfg_.grad_clip) : params_.grad_norm();
}

// NaN guard (STYLE B9): keep the evidence, stop with a clear message.
RunStatus TrainRun::stop_non_finite(const TrainBatch& batch, const StepLoss& sl, double gnorm) {
  const double loss = sl.loss;
  const std::string dbg = opt_.dir + "/debug/" + step_name(step_ + 1);
  fs::create_directories(opt_.dir + "/debug");
  nlohmann::json extra;
  extra["debug"] = {{"reason", std::isfinite(loss) ? "non-finite gradient norm" : "non-finite loss"},
                    {"failed_step", step_ + 1},
                    {"loss", std::isfinite(loss) ? nlohmann::json(loss) : nlohmann::json(std::to_string(loss))},
                    {"batch_rooms", batch.nodes.uids},
                    {"batch_seed", batch.seed}};
  nlohmann::json tj = nlohmann::json::object();
  for (const auto& [n, v] : sl.terms) tj[n] = std::to_string(v);
  extra["debug"]["terms"] = tj;
  if (lead_) write_checkpoint(dbg, CheckpointContents::Full, false, extra);
  std::ostringstream os;
  os << "training stopped at step " << step_ + 1 << ": " << (std::isfinite(loss) ? "non-finite gradient" : "non-finite loss")
     << " (loss " << loss;
  for (const auto& [n, v] : sl.terms) os << ", " << n << " " << v;
  os << ", grad norm " << gnorm << "); batch rooms:";
  for (size_t i = 0; i < batch.nodes.uids.size() && i < 8; ++i) os << " " << batch.nodes.uids[i];
  if (batch.nodes.uids.size() > 8) os << " ...";
  os << "; debug checkpoint (parameters before the step): " << dbg
     << ". Lower the learning rate, raise grad_clip or check these rooms.";
  res_.message = os.str();
  log_write({{"split", "error"}, {"step", step_ + 1}, {"message", res_.message}});
  note(res_.message);
  return RunStatus::NonFinite;
}

void TrainRun::log_step(const StepLoss& sl, double gnorm, double cur_lr) {
  nlohmann::json rec = {{"split", "train"}, {"step", step_}, {"loss", sl.loss}};
  for (const auto& [n, v] : sl.terms) rec[n] = v;
  for (const auto& [n, v] : sl.metrics) rec[n] = v;
  rec["grad_norm"] = gnorm;
  rec["lr"] = cur_lr;
  rec["time_s"] = clock_.seconds();
  log_write(rec);
  res_.last_loss = sl.loss;
  if (opt_.progress && lead_) progress_.update(step_, sl.terms, sl.loss, step_ - first_, train_s_);
  if (opt_.on_step) opt_.on_step(StepRecord{step_, sl.loss, sl.terms, gnorm, cur_lr});
}

// One update; a status when the run must stop (non-finite loss or gradient).
std::optional<RunStatus> TrainRun::train_step() {
  Stopwatch sw;
  const uint64_t draw = opt_.overfit_one_batch ? 0 : static_cast<uint64_t>(step_);
  // Every rank draws the global batch and the global noise and keeps its rows.
  TrainBatch batch = fixed_ ? *fixed_ : data_.train_batch(step_, opt_.batch_size);
  if (!fixed_ && !shard_.whole()) batch = slice_batch(batch, shard_.lo, shard_.hi);
  task_.begin_step(step_);
  StepLoss sl = step_loss(batch, draw);
  const double gnorm = backward(sl);
  if (!std::isfinite(sl.loss) || !std::isfinite(gnorm)) return stop_non_finite(batch, sl, gnorm);
  const double cur_lr = lr_.lr(step_);
  adamw_.step(cur_lr);
  ema_.update();
  ++step_;
  train_s_ += sw.seconds();
  log_step(sl, gnorm, cur_lr);
  return std::nullopt;
}

// Validation, sampled validation and the periodic checkpoint after an update.
void TrainRun::after_step() {
  const bool last = step_ == opt_.steps;
  if (n_val_ > 0 && cfg_.val_every > 0 && (step_ % cfg_.val_every == 0 || last)) validate();
  // Before the checkpoint of this step, so that its log_bytes include the sample line.
  if (sampler_ && (step_ % cfg_.sample_every == 0 || last)) sample_validate();
  if (!last && cfg_.checkpoint_every > 0 && step_ % cfg_.checkpoint_every == 0) checkpoint(false);
}

// The run's summary: status, counters, communication figures.
RunResult TrainRun::finish(RunStatus s) {
  comm_.barrier();  // rank 0's files are complete before any rank moves on (the next task reads them)
  const CommStats& cs = comm_.stats();
  res_.comm_seconds = cs.grad_seconds + cs.small_seconds - comm0_.grad_seconds - comm0_.small_seconds;
  res_.grad_reduce_seconds = cs.grad_seconds - comm0_.grad_seconds;
  res_.reduced_bytes_per_step = dist_ ? params_.numel() * static_cast<int64_t>(sizeof(float)) : 0;
  res_.status = s;
  res_.step = step_;
  res_.steps_this_run = step_ - first_;
  res_.train_seconds = train_s_;
  res_.it_per_s = train_s_ > 0 ? res_.steps_this_run / train_s_ : 0;
  res_.best = best_.to_json();
  if (res_.sample_runs > 0)
    note(detail::cat("sampled validation: ", res_.sample_runs, " runs, ", res_.sample_seconds, " s (",
                     100.0 * res_.sample_seconds / std::max(1e-9, clock_.seconds()), "% of this run's wall time)"));
  if (dist_ && res_.steps_this_run > 0)
    note(detail::cat("allreduce: ", res_.reduced_bytes_per_step, " B of gradients per step, ",
                     1000.0 * res_.grad_reduce_seconds / res_.steps_this_run, " ms per step (",
                     1000.0 * res_.comm_seconds / res_.steps_this_run, " ms with the small collectives; ",
                     train_s_ > 0 ? 100.0 * res_.comm_seconds / train_s_ : 0.0, "% of the step time)"));
  if (lead_) progress_.finish();
  return res_;
}

RunResult TrainRun::run() {
  if (resume()) return res_;
  if (lead_) log_file_.emplace(opt_.dir + "/log.jsonl", log_keep_);
  val_bs_ = cfg_.val_batch_size > 0 ? cfg_.val_batch_size : opt_.batch_size;
  n_val_ = data_.num_rooms(Split::Val) ? data_.num_val_batches(val_bs_, cfg_.val_batches) : 0;
  if (cfg_.val_every > 0 && n_val_ == 0) note("no validation rooms: validation loss is not computed");
  sampler_ = lead_ && cfg_.sample_metrics ? opt_.sampler : nullptr;
  log_sample_reference();

  task_.set_training(true);
  clock_.reset();
  first_ = step_;
  if (opt_.overfit_one_batch) fixed_ = slice_batch(data_.train_batch(0, opt_.batch_size), shard_.lo, shard_.hi);
  if (dist_)
    note(detail::cat("data parallel: ", comm_.description(), ", ", shard_.batch / comm_.size(), "-",
                     (shard_.batch + comm_.size() - 1) / comm_.size(), " of ", shard_.batch, " rooms per rank, ",
                     params_.numel() * 4, " gradient bytes per step in buckets of ", comm_.bucket_bytes() >> 20,
                     " MiB"));
  while (step_ < opt_.steps) {
    if (auto stop = stop_requested()) return finish(*stop);
    if (auto failed = train_step()) return finish(*failed);
    after_step();
  }
  checkpoint(true);
  if (lead_) write_checkpoint(opt_.dir + "/model.ckpt", CheckpointContents::Inference, true, nlohmann::json::object());
  note("done: " + std::to_string(step_) + " steps, " + res_.checkpoint + ", inference weights " + opt_.dir +
       "/model.ckpt");
  return finish(RunStatus::Completed);
}

}  // namespace

RunResult Trainer::run() {
  // Data parallel (train/distributed.h): every rank runs the loop on its rows of
  // the same global batch and its share of the val batches; rank 0 alone logs and
  // writes files.
  Communicator& comm = Communicator::current();
  if (comm.distributed() && opt_.batch_size < comm.size())
    throw InputError(SourceLoc{cfg_.source, 0, 0, "batch_size"},
                     detail::cat("a batch of ", opt_.batch_size, " rooms cannot be split over ", comm.size(),
                                 " ranks (each needs at least one room)"));
  RunResult res;
  res.ranks = comm.size();
  fs::create_directories(opt_.dir);
  TrainRun run(task_, data_, cfg_, opt_, comm, res);
  return run.run();
}

}  // namespace caslayout::train
