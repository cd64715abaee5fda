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

#include "core/checkpoint_io.h"
#include "core/error.h"
#include "core/timer.h"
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

constexpr const char* kFormat = "caslayout-train-checkpoint";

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

RunResult Trainer::run() {
  RunResult res;
  // Data parallel (train/distributed.h): every rank runs this loop on its rows of
  // the same global batch and its share of the val batches; rank 0 alone logs and
  // writes files.
  Communicator& comm = Communicator::current();
  const bool dist = comm.distributed(), lead = comm.rank() == 0;
  if (dist && opt_.batch_size < comm.size())
    throw InputError(SourceLoc{cfg_.source, 0, 0, "batch_size"},
                     detail::cat("a batch of ", opt_.batch_size, " rooms cannot be split over ", comm.size(),
                                 " ranks (each needs at least one room)"));
  const ShardRange shard = shard_range(opt_.batch_size, comm.rank(), comm.size());
  res.ranks = comm.size();
  const CommStats comm0 = comm.stats();
  fs::create_directories(opt_.dir);
  nn::ParamBuffer params(task_.parameters(), cfg_.decay_matrices_only ? nn::decay_matrices_only : nn::decay_all);
  nn::AdamW adamw(params, cfg_.adamw);
  nn::Ema ema(params, cfg_.ema);
  nn::LrSchedule lr = cfg_.lr;
  lr.base_lr = cfg_.adamw.lr;
  lr.steps_per_epoch = data_.batches_per_epoch(opt_.batch_size);
  if (lr.shape == nn::LrShape::Cosine && lr.total_steps == 0) lr.total_steps = opt_.steps;
  // The config has checked the restarts against the schedule (check_schedule_lengths);
  // validate() only guards callers that build RunOptions themselves.
  lr.restarts = opt_.cosine_restarts;
  lr.validate();

  ProgressLine progress(opt_.progress ? *opt_.progress : std::cerr, task_.name(), opt_.steps, opt_.progress_tty,
                        cfg_.progress_every);
  auto note = [&](const std::string& s) {
    if (opt_.progress && lead) progress.note(s);
  };

  // ---- resume ------------------------------------------------------------------
  int64_t step = 0, log_keep = -1;
  BestTracker best;
  if (!opt_.keep_best.empty()) best = BestTracker(opt_.keep_best, sample_metric_lower_is_better(opt_.keep_best));
  bool reference_logged = false;
  const std::string latest = latest_checkpoint(opt_.dir);
  if (!opt_.resume && !latest.empty())
    throw InputError(SourceLoc{opt_.dir, 0, 0, ""},
                     "this directory already holds a run (" + fs::path(latest).filename().string() +
                         "); pass --resume to continue it or choose another --out");
  if (opt_.resume && latest.empty()) {
    note("nothing to resume in " + opt_.dir + ": starting at step 0");
  } else if (opt_.resume) {
    CheckpointReader r(latest);
    const auto& m = r.meta();
    if (!m.contains("format") || m["format"] != kFormat)
      throw InputError(SourceLoc{latest, 0, 0, "meta/format"}, "not a caslayout training checkpoint");
    if (m.value("task", std::string()) != task_.name())
      throw InputError(SourceLoc{latest, 0, 0, "meta/task"},
                       "checkpoint of task \"" + m.value("task", std::string()) + "\", resuming \"" + task_.name() + "\"");
    if (m.value("seed", uint64_t{0}) != cfg_.seed)
      throw InputError(SourceLoc{latest, 0, 0, "meta/seed"},
                       "the checkpoint was trained with seed " + std::to_string(m.value("seed", uint64_t{0})) +
                           ", the config says " + std::to_string(cfg_.seed) + " (resuming would not be exact)");
    task_.load_model(r, "model");
    adamw.load_state(r, "adamw");
    ema.load_state(r, "ema");
    step = m.value("step", int64_t{0});
    log_keep = m.value("log_bytes", int64_t{-1});
    if (m.contains("best")) best.restore(m["best"]);
    reference_logged = m.value("sample_reference_logged", false);
    res.checkpoint = latest;
    if (m.value("completed", false) && step >= opt_.steps) {
      note("already complete at step " + std::to_string(step) + " (" + latest + ")");
      res.step = step;
      return res;
    }
    note("resumed from " + latest + " at step " + std::to_string(step));
  }
  std::optional<JsonlLog> log_file;
  if (lead) log_file.emplace(opt_.dir + "/log.jsonl", log_keep);
  auto log_write = [&](const nlohmann::json& rec) {
    if (log_file) log_file->write(rec);
  };

  // ---- checkpoints -----------------------------------------------------------------
  auto header = [&](bool completed) {
    nlohmann::json m;
    m["format"] = kFormat;
    m["task"] = task_.name();
    m["step"] = step;
    m["steps"] = opt_.steps;
    m["completed"] = completed;
    m["seed"] = cfg_.seed;
    m["rng"] = {{"scheme", "per-step: every draw of step s seeded by derive_seed(seed, stream, s) (train/seeds.h)"},
                {"streams", {{"data_order", 1}, {"augment", 2}, {"noise", 3}, {"dropout", 4}}}};
    m["batch_size"] = opt_.batch_size;
    m["overfit_one_batch"] = opt_.overfit_one_batch;
    m["log_bytes"] = log_file ? log_file->bytes() : int64_t{0};
    m["data_parallel"] = {{"ranks", comm.size()}, {"note", "rank-independent: resume on any number of ranks"}};
    m["inference_weights"] = "ema";
    m["best"] = best.to_json();
    m["sample_reference_logged"] = reference_logged;
    m["task_header"] = task_.header();
    m["data"] = opt_.header;
    m["train_config"] = cfg_.resolved;
    return m;
  };
  auto write_full = [&](const std::string& path, bool completed, const nlohmann::json& extra) {
    CheckpointWriter w;
    w.meta() = header(completed);
    w.meta().update(extra);
    task_.save_model(w, "model");
    adamw.save_state(w, "adamw");
    ema.save_state(w, "ema");
    w.write(path);
  };
  auto checkpoint = [&](bool completed) {
    const std::string path = opt_.dir + "/" + step_name(step);
    if (dist) {
      // The replicas apply the same reduced gradient, so their parameters must agree bit for bit.
      const double h = buffer_hash(params.values().data(), static_cast<size_t>(params.numel()));
      double v[2] = {h, -h};
      comm.max(v, 2);
      CL_CHECK(v[0] == -v[1], "the ranks' parameters diverged by step ", step, " (MPI reductions differ between ranks)");
    }
    res.checkpoint = path;
    if (!lead) return;
    write_full(path, completed, nlohmann::json::object());
    auto files = step_files(opt_.dir);
    for (size_t i = 0; i + static_cast<size_t>(cfg_.keep_checkpoints) < files.size(); ++i)
      std::remove(files[i].second.c_str());
  };
  // The inference file (EMA weights and the header) at `path`; `extra` joins the meta.
  auto write_inference_to = [&](const std::string& path, bool completed, const nlohmann::json& extra) {
    EmaWeightsIn in_ema(ema);
    CheckpointWriter w;
    w.meta() = header(completed);
    w.meta().update(extra);
    task_.save_model(w, "model");
    w.write(path);
  };
  auto write_inference = [&]() {
    if (lead) write_inference_to(opt_.dir + "/model.ckpt", true, nlohmann::json::object());
  };

  // ---- validation (EMA weights, no grad, fixed draws) --------------------------------
  const int val_bs = cfg_.val_batch_size > 0 ? cfg_.val_batch_size : opt_.batch_size;
  const int n_val = data_.num_rooms(Split::Val) ? data_.num_val_batches(val_bs, cfg_.val_batches) : 0;
  if (cfg_.val_every > 0 && n_val == 0) note("no validation rooms: validation loss is not computed");
  auto validate = [&]() -> double {
    double total = 0;
    std::vector<std::pair<std::string, double>> terms;
    {
      EmaWeightsIn in_ema(ema);
      task_.set_training(false);
      try {
        NoGradGuard ng;
        // Data parallel: whole val batches are dealt out (batch i to rank i mod N), so
        // each batch's loss is the one-process value and only the mean is reduced.
        for (int i = comm.rank(); i < n_val; i += comm.size()) {
          TrainBatch b = data_.val_batch(i, val_bs);
          diffusion::SeededRandom noise(derive_seed(cfg_.seed, SeedStream::ValNoise, static_cast<uint64_t>(i)));
          Rng rng(derive_seed(cfg_.seed, SeedStream::ValDropout, static_cast<uint64_t>(i)));
          LossTerms lt = task_.loss(b, TaskRandom{noise, rng});
          total += lt.total.value()[0] / n_val;
          auto v = values(lt);
          if (terms.empty()) terms.assign(v.size(), {"", 0.0});
          for (size_t k = 0; k < v.size(); ++k) terms[k] = {v[k].first, terms[k].second + v[k].second / n_val};
        }
      } catch (...) {
        task_.set_training(true);
        throw;
      }
      task_.set_training(true);
    }
    if (dist) {
      // Rank 0 always holds batch 0, hence the term names; ranks without a batch add zeros.
      double k = static_cast<double>(terms.size());
      comm.max(&k, 1);
      terms.resize(static_cast<size_t>(k), {"", 0.0});
      std::vector<double> v = {total};
      for (const auto& t : terms) v.push_back(t.second);
      comm.sum(v.data(), v.size());
      total = v[0];
      for (size_t j = 0; j < terms.size(); ++j) terms[j].second = v[1 + j];
    }
    nlohmann::json rec = {{"split", "val"}, {"step", step}, {"loss", total}};
    std::ostringstream os;
    os << "val step " << step << ": loss " << total;
    for (const auto& [n, v] : terms) rec[n] = v, os << " " << n << " " << v;
    log_write(rec);
    note(os.str() + " (EMA weights, " + std::to_string(n_val) + " batches)");
    res.val_loss = total;
    return total;
  };

  // ---- sampled validation (train/sample_metrics.h) ------------------------------------
  SampledValidator* const sampler = lead && cfg_.sample_metrics ? opt_.sampler : nullptr;
  auto log_scores = [&](const char* split, const Scores& sc, double seconds) {
    nlohmann::json rec = {{"split", split}, {"step", step}};
    std::ostringstream os;
    os << (std::string(split) == "sample" ? "sample" : "real val rooms") << " step " << step << ":";
    for (const auto& [n, v] : sc) rec[n] = v, os << " " << n << " " << v;
    if (seconds >= 0) rec["seconds"] = seconds, os << " (" << static_cast<int>(seconds * 1000) << " ms)";
    log_write(rec);
    note(os.str());
  };
  if (sampler && !reference_logged) {
    note("sampled validation every " + std::to_string(cfg_.sample_every) + " steps: " + sampler->describe());
    const Scores ref = sampler->reference();
    if (!ref.empty()) log_scores("sample_reference", ref, -1);
    reference_logged = true;
  }
  auto sample_validate = [&]() {
    Stopwatch sw;
    const std::string weights = opt_.dir + "/sample_weights.ckpt";
    write_inference_to(weights, false, nlohmann::json::object());
    const Scores sc = sampler->score(weights);
    const double secs = sw.seconds();
    res.sample_runs += 1;
    res.sample_seconds += secs;
    log_scores("sample", sc, secs);
    if (best.offer(step, sc)) {
      write_inference_to(best_checkpoint(opt_.dir), false, {{"best", best.to_json()}});
      note("best " + best.metric() + " so far: " + std::to_string(best.value()) + " -> " + best_checkpoint(opt_.dir));
    }
    std::remove(weights.c_str());
    res.sample_seconds += sw.seconds() - secs;  // the best.ckpt write
  };

  // ---- the loop ----------------------------------------------------------------------
  task_.set_training(true);
  Stopwatch clock;
  double train_s = 0;
  const int64_t first = step;
  std::optional<TrainBatch> fixed;
  if (opt_.overfit_one_batch) fixed = slice_batch(data_.train_batch(0, opt_.batch_size), shard.lo, shard.hi);
  if (dist)
    note(detail::cat("data parallel: ", comm.description(), ", ", shard.batch / comm.size(), "-", (shard.batch + comm.size() - 1) / comm.size(),
                     " of ", shard.batch, " rooms per rank, ", params.numel() * 4, " gradient bytes per step in buckets of ",
                     comm.bucket_bytes() >> 20, " MiB"));
  auto finish = [&](RunStatus s) {
    comm.barrier();  // rank 0's files are complete before any rank moves on (the next task reads them)
    const CommStats& cs = comm.stats();
    res.comm_seconds = cs.grad_seconds + cs.small_seconds - comm0.grad_seconds - comm0.small_seconds;
    res.grad_reduce_seconds = cs.grad_seconds - comm0.grad_seconds;
    res.reduced_bytes_per_step = dist ? params.numel() * static_cast<int64_t>(sizeof(float)) : 0;
    res.status = s;
    res.step = step;
    res.steps_this_run = step - first;
    res.train_seconds = train_s;
    res.it_per_s = train_s > 0 ? res.steps_this_run / train_s : 0;
    res.best = best.to_json();
    if (res.sample_runs > 0)
      note(detail::cat("sampled validation: ", res.sample_runs, " runs, ", res.sample_seconds, " s (",
                       100.0 * res.sample_seconds / std::max(1e-9, clock.seconds()), "% of this run's wall time)"));
    if (dist && res.steps_this_run > 0)
      note(detail::cat("allreduce: ", res.reduced_bytes_per_step, " B of gradients per step, ",
                       1000.0 * res.grad_reduce_seconds / res.steps_this_run, " ms per step (",
                       1000.0 * res.comm_seconds / res.steps_this_run, " ms with the small collectives; ",
                       train_s > 0 ? 100.0 * res.comm_seconds / train_s : 0.0, "% of the step time)"));
    if (lead) progress.finish();
    return res;
  };
  auto local_stop = [&]() { return opt_.stop && opt_.stop->load(); };
  auto local_deadline = [&]() { return opt_.deadline && std::chrono::steady_clock::now() >= *opt_.deadline; };
  // Data parallel: one rank's signal or clock decides for all (a rank that stopped
  // alone would leave the others blocked in the gradient allreduce). The flags ride
  // on each step's loss allreduce; only the first step asks separately.
  std::optional<std::array<double, 2>> agreed;
  while (step < opt_.steps) {
    bool stop_now = local_stop(), out_of_time = local_deadline();
    if (dist) {
      if (!agreed) {
        agreed = std::array<double, 2>{stop_now ? 1.0 : 0.0, out_of_time ? 1.0 : 0.0};
        comm.max(agreed->data(), 2);
      }
      stop_now = (*agreed)[0] > 0, out_of_time = (*agreed)[1] > 0;
      agreed.reset();
    }
    if (stop_now) {
      checkpoint(false);
      note("interrupted: checkpoint " + res.checkpoint + " (continue with --resume)");
      return finish(RunStatus::Interrupted);
    }
    if (out_of_time) {
      checkpoint(false);
      note("time limit reached: checkpoint " + res.checkpoint + " (continue with --resume)");
      return finish(RunStatus::TimeLimit);
    }
    Stopwatch sw;
    const uint64_t draw = opt_.overfit_one_batch ? 0 : static_cast<uint64_t>(step);
    // Every rank draws the global batch and the global noise and keeps its rows.
    TrainBatch batch = fixed ? *fixed : data_.train_batch(step, opt_.batch_size);
    if (!fixed && !shard.whole()) batch = slice_batch(batch, shard.lo, shard.hi);
    diffusion::SeededRandom noise_all(derive_seed(cfg_.seed, SeedStream::Noise, draw));
    RowShardRandom noise_rows(noise_all, shard);
    diffusion::RandomSource& noise = shard.whole() ? static_cast<diffusion::RandomSource&>(noise_all) : noise_rows;
    Rng rng = shard_rng(derive_seed(cfg_.seed, SeedStream::Dropout, draw), shard);
    params.zero_grad();
    LossTerms lt = task_.loss(batch, TaskRandom{noise, rng});
    double loss = lt.total.value()[0];
    auto terms = values(lt);
    auto metrics = lt.metrics;
    std::optional<ShardLoss> shared;
    if (dist) {
      // The global loss first (one small allreduce of counts and weighted terms):
      // it gives every rank the weights of its share and the same NaN-guard decision.
      std::vector<double> v = loss_contribution(lt, shard);
      v.push_back(local_stop() ? 1.0 : 0.0);
      v.push_back(local_deadline() ? 1.0 : 0.0);
      comm.sum(v.data(), v.size());
      agreed = std::array<double, 2>{v[v.size() - 2], v[v.size() - 1]};  // for the next step's stop check
      v.resize(v.size() - 2);
      shared = finish_loss(lt, shard, v);
      loss = shared->loss, terms = shared->terms, metrics = shared->metrics;
    }
    double gnorm = std::numeric_limits<double>::quiet_NaN();
    if (std::isfinite(loss)) {
      if (!dist) {
        lt.total.backward();
      } else {
        Var obj = shard_objective(lt, *shared);
        if (obj.defined()) obj.backward();
        comm.sum_buckets(params.grads().data(), static_cast<size_t>(params.numel()));
      }
      // On the reduced gradient: identical on every rank, so all clip alike.
      gnorm = cfg_.grad_clip > 0 ? params.clip_grad_norm(cfg_.grad_clip) : params.grad_norm();
    }
    if (!std::isfinite(loss) || !std::isfinite(gnorm)) {
      // NaN guard (STYLE B9): keep the evidence, stop with a clear message.
      const std::string dbg = opt_.dir + "/debug/" + step_name(step + 1);
      fs::create_directories(opt_.dir + "/debug");
      nlohmann::json extra;
      extra["debug"] = {{"reason", std::isfinite(loss) ? "non-finite gradient norm" : "non-finite loss"},
                        {"failed_step", step + 1},
                        {"loss", std::isfinite(loss) ? nlohmann::json(loss) : nlohmann::json(std::to_string(loss))},
                        {"batch_rooms", batch.nodes.uids},
                        {"batch_seed", batch.seed}};
      nlohmann::json tj = nlohmann::json::object();
      for (const auto& [n, v] : terms) tj[n] = std::to_string(v);
      extra["debug"]["terms"] = tj;
      if (lead) write_full(dbg, false, extra);
      std::ostringstream os;
      os << "training stopped at step " << step + 1 << ": " << (std::isfinite(loss) ? "non-finite gradient" : "non-finite loss")
         << " (loss " << loss;
      for (const auto& [n, v] : terms) os << ", " << n << " " << v;
      os << ", grad norm " << gnorm << "); batch rooms:";
      for (size_t i = 0; i < batch.nodes.uids.size() && i < 8; ++i) os << " " << batch.nodes.uids[i];
      if (batch.nodes.uids.size() > 8) os << " ...";
      os << "; debug checkpoint (parameters before the step): " << dbg
         << ". Lower the learning rate, raise grad_clip or check these rooms.";
      res.message = os.str();
      log_write({{"split", "error"}, {"step", step + 1}, {"message", res.message}});
      note(res.message);
      return finish(RunStatus::NonFinite);
    }
    const double cur_lr = lr.lr(step);
    adamw.step(cur_lr);
    ema.update();
    ++step;
    train_s += sw.seconds();

    nlohmann::json rec = {{"split", "train"}, {"step", step}, {"loss", loss}};
    for (const auto& [n, v] : terms) rec[n] = v;
    for (const auto& [n, v] : metrics) rec[n] = v;
    rec["grad_norm"] = gnorm;
    rec["lr"] = cur_lr;
    rec["time_s"] = clock.seconds();
    log_write(rec);
    res.last_loss = loss;
    if (opt_.progress && lead) progress.update(step, terms, loss, step - first, train_s);
    if (opt_.on_step) opt_.on_step(StepRecord{step, loss, terms, gnorm, cur_lr});

    const bool last = step == opt_.steps;
    if (n_val > 0 && cfg_.val_every > 0 && (step % cfg_.val_every == 0 || last)) validate();
    // Before the checkpoint of this step, so that its log_bytes include the sample line.
    if (sampler && (step % cfg_.sample_every == 0 || last)) sample_validate();
    if (!last && cfg_.checkpoint_every > 0 && step % cfg_.checkpoint_every == 0) checkpoint(false);
  }
  checkpoint(true);
  write_inference();
  note("done: " + std::to_string(step) + " steps, " + res.checkpoint + ", inference weights " + opt_.dir + "/model.ckpt");
  return finish(RunStatus::Completed);
}

}  // namespace caslayout::train
