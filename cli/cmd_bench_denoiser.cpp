// `caslayout bench denoiser`: the PyTorch reference denoiser's workload
// (ref_denoiser.py, outside this repo) on caslayout's own layers, with the same
// flags and JSON keys, so the comparison script compare_denoiser.py can run both
// side by side: forward (infer.<B>), training step (train.<B>: forward + MSE +
// backward + AdamW) and a 15-step DDIM loop (sample.<B>_cache<0|1>).
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli/args.h"
#include "cli/bench_reference_denoiser.h"
#include "cli/command.h"
#include "cli/json_out.h"
#include "core/allocator.h"
#include "core/grad_check.h"
#include "core/ops/elementwise.h"
#include "core/ops/loss.h"
#include "core/parallel.h"
#include "core/timer.h"
#include "nn/adamw.h"
#include "nn/param_buffer.h"

namespace caslayout::cli {
namespace {

// time_median plus the process CPU time per run: on this shared machine wall
// times swing with the other jobs, while CPU time at --threads 1 stays a stable
// measure of the work itself (at 2 threads it includes OpenMP's spin-waits).
struct BenchTiming {
  TimingResult wall;
  double cpu_median_s = 0;
};

double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

template <typename F>
BenchTiming time_bench(F&& f, int warmup, int repeats, double budget_s) {
  std::vector<double> cpu;
  auto timed = [&] {
    const double c0 = process_cpu_s();
    f();
    cpu.push_back(process_cpu_s() - c0);
  };
  BenchTiming r;
  r.wall = time_median(timed, warmup, repeats, budget_s);
  cpu.erase(cpu.begin(), cpu.begin() + std::min<size_t>(cpu.size(), static_cast<size_t>(warmup)));
  r.cpu_median_s = median_of(cpu);
  return r;
}

nlohmann::json timing_json(const BenchTiming& r) {
  return {{"median_s", r.wall.median_s}, {"min_s", r.wall.min_s}, {"n", r.wall.repeats},
          {"cpu_median_s", r.cpu_median_s}};
}

// ᾱ(t) of the cosine schedule used by the reference (t in [0, 1]).
float cosine_alpha_bar(float t) {
  float c = std::cos((t + 0.008f) / 1.008f * 3.14159265358979f / 2.f);
  return c * c;
}

Tensor normal(const Shape& s, Rng& rng) {
  Tensor t(s);
  for (int64_t i = 0; i < t.numel(); ++i) t[i] = rng.normal();
  return t;
}

// The reference's deterministic 15-step DDIM loop (ε prediction).
Tensor ddim_sample(const RefDenoiser& model, const Var& ctx, int steps, int64_t feat, int64_t n, bool cache,
                   Rng& rng) {
  NoGradGuard ng;
  const int64_t B = ctx.size(0);
  Tensor x = normal({B, n, feat}, rng);
  std::vector<nn::KvCache> kvs;
  if (cache) kvs = model.context_kv(ctx, n);
  Tensor t({B});
  for (int i = 0; i < steps; ++i) {
    const float tc = 1.f - float(i) / steps, tn = 1.f - float(i + 1) / steps;
    const float a = cosine_alpha_bar(tc), an = cosine_alpha_bar(tn);
    t.fill(tc);
    Tensor eps = model.forward(Var(x), t, ctx, cache ? &kvs : nullptr).value();
    const float sa = std::sqrt(a), s1a = std::sqrt(1 - a), san = std::sqrt(an), s1an = std::sqrt(1 - an);
    float* px = x.data();
    const float* pe = eps.data();
    for (int64_t k = 0; k < x.numel(); ++k) {
      const float x0 = (px[k] - s1a * pe[k]) / sa;
      px[k] = san * x0 + s1an * pe[k];
    }
  }
  return x;
}

// --serial-tokens: a count >= 0, or -1 for "auto" (calibrate).
int64_t parse_serial_tokens(const std::string& serial_arg) {
  if (serial_arg == "auto") return -1;
  int64_t serial_tokens = -1;
  try {
    size_t used = 0;
    serial_tokens = std::stoll(serial_arg, &used);
    if (used != serial_arg.size()) throw std::invalid_argument(serial_arg);
  } catch (const std::exception&) {
    throw UsageError("caslayout bench denoiser: --serial-tokens must be a number >= 0 or 'auto', got '" + serial_arg +
                     "'");
  }
  if (serial_tokens < 0) throw UsageError("caslayout bench denoiser: --serial-tokens must be >= 0 or 'auto'");
  return serial_tokens;
}

// The workload of one run: the reference's sizes and the repetition level.
struct BenchShape {
  int n = 32, ctx_tokens = 64, feat = 32, d = 256, steps = 15, threads = 2;
  bool quick = false;
};

// Interleaved rounds of batch-1 forwards on one thread and per-op on all threads; the
// faster median decides the one-thread threshold for every batch-1 measurement.
int64_t calibrate_serial_tokens(RefDenoiser& model, const BenchShape& sh, Rng& rng) {
  const int n = sh.n, ctx_tokens = sh.ctx_tokens, feat = sh.feat, d = sh.d, threads = sh.threads;
  const bool quick = sh.quick;
  Var x(normal({1, n, feat}, rng)), ctx(normal({1, ctx_tokens, d}, rng));
  Tensor t(Shape{1});
  t[0] = 0.5f;
  std::vector<double> one, all;
  for (int round = 0; round < (quick ? 8 : 16); ++round)
    for (int64_t st : {int64_t{n}, int64_t{0}}) {
      model.set_serial_tokens(st);
      Stopwatch tm;
      for (int k = 0; k < 5; ++k) { NoGradGuard ng; model.forward(x, t, ctx); }
      (st ? one : all).push_back(tm.seconds() / 5);
    }
  const double m1 = median_of(one), ma = median_of(all);
  const int64_t serial_tokens = (threads > 1 && m1 < ma) ? n : 0;
  model.set_serial_tokens(serial_tokens);
  std::printf("[calibrate] batch-1 forward: one thread %.3f ms, %d threads per op %.3f ms -> %s\n", m1 * 1e3,
              threads, ma * 1e3, serial_tokens ? "one thread at batch 1" : "per-op threads at batch 1");
  return serial_tokens;
}

// Forward latency per batch size (no grad).
nlohmann::json measure_forward(const RefDenoiser& model, const BenchShape& sh, const std::vector<int64_t>& ib, Rng& rng) {
  const int n = sh.n, ctx_tokens = sh.ctx_tokens, feat = sh.feat, d = sh.d;
  const bool quick = sh.quick;
  nlohmann::json out;
  for (int64_t B : ib) {
    Var x(normal({B, n, feat}, rng)), ctx(normal({B, ctx_tokens, d}, rng));
    Tensor t(Shape{B});
    for (int64_t i = 0; i < B; ++i) t[i] = rng.uniform();
    auto r = time_bench([&] { NoGradGuard ng; model.forward(x, t, ctx); }, 5, quick ? 20 : 50, quick ? 0.5 : 2.0);
    std::printf("[infer] batch %4lld: median %8.3f ms (min %.3f, n=%d; cpu %.3f ms)\n", static_cast<long long>(B),
                r.wall.median_s * 1e3, r.wall.min_s * 1e3, r.wall.repeats, r.cpu_median_s * 1e3);
    std::fflush(stdout);
    out[std::to_string(B)] = timing_json(r);
  }
  return out;
}

// A training step (forward + MSE + backward + AdamW) per batch size.
nlohmann::json measure_training(RefDenoiser& model, nn::ParamBuffer& params, nn::AdamW& opt, const BenchShape& sh,
                                const std::vector<int64_t>& tb, Rng& rng) {
  const int n = sh.n, ctx_tokens = sh.ctx_tokens, feat = sh.feat, d = sh.d;
  const bool quick = sh.quick;
  nlohmann::json out;
  for (int64_t B : tb) {
    Tensor x0 = normal({B, n, feat}, rng);
    Var ctx(normal({B, ctx_tokens, d}, rng));
    auto step = [&] {
      Tensor t({B}), noise = normal({B, n, feat}, rng), xt({B, n, feat});
      const int64_t per = n * feat;
      for (int64_t b = 0; b < B; ++b) {
        t[b] = rng.uniform();
        const float ab = cosine_alpha_bar(t[b]), s = std::sqrt(ab), s1 = std::sqrt(1 - ab);
        for (int64_t k = 0; k < per; ++k) xt[b * per + k] = s * x0[b * per + k] + s1 * noise[b * per + k];
      }
      Var loss = masked_mse(model.forward(Var(xt), t, ctx), Var(noise), Tensor(), float(B * per));
      params.zero_grad();
      loss.backward();
      opt.step();
    };
    const int iters = (B >= 256) ? (quick ? 5 : 10) : (quick ? 10 : 30);
    auto r = time_bench(step, 2, iters, 0.0);
    std::printf("[train] batch %4lld: median %8.1f ms/step (min %.1f, n=%d; cpu %.1f ms)\n", static_cast<long long>(B),
                r.wall.median_s * 1e3, r.wall.min_s * 1e3, r.wall.repeats, r.cpu_median_s * 1e3);
    std::fflush(stdout);
    out[std::to_string(B)] = timing_json(r);
  }
  return out;
}

// The DDIM sampling loop per batch size, without and with cached context K/V.
nlohmann::json measure_sampling(const RefDenoiser& model, const BenchShape& sh, const std::vector<int64_t>& sb, Rng& rng) {
  const int n = sh.n, ctx_tokens = sh.ctx_tokens, feat = sh.feat, d = sh.d, steps = sh.steps;
  const bool quick = sh.quick;
  nlohmann::json out;
  for (int64_t B : sb) {
    Var ctx(normal({B, ctx_tokens, d}, rng));
    for (bool cache : {false, true}) {
      // Fresh pool memory mapped after the first run: a steady-state sampling
      // loop must map none (docs/design/performance.md §5.2).
      int runs = 0;
      uint64_t fresh_after_first = 0;
      auto r = time_bench(
          [&] {
            ddim_sample(model, ctx, steps, feat, n, cache, rng);
            if (++runs == 1) fresh_after_first = pool_stats().fresh_bytes;
          },
          2, quick ? 5 : (B >= 32 ? 9 : 15), quick ? 0.5 : 2.0);
      const uint64_t steady_fresh = pool_stats().fresh_bytes - fresh_after_first;
      std::printf("[sample] batch %4lld %d steps ctx-KV-cache=%s: median %8.2f ms/loop (%.3f ms/scene; cpu %.2f ms; "
                  "%llu bytes mapped after run 1 of %d)\n",
                  static_cast<long long>(B), steps, cache ? "on " : "off", r.wall.median_s * 1e3,
                  r.wall.median_s / B * 1e3, r.cpu_median_s * 1e3, static_cast<unsigned long long>(steady_fresh),
                  runs);
      std::fflush(stdout);
      nlohmann::json j = timing_json(r);
      j["fresh_bytes_after_first_run"] = steady_fresh;
      j["per_scene_s"] = r.wall.median_s / B;
      out[std::to_string(B) + "_cache" + (cache ? "1" : "0")] = j;
    }
  }
  return out;
}

int run_bench_denoiser(const std::vector<std::string>& args) {
  RefDenoiserConfig cfg;
  int n = 32, ctx_tokens = 64, steps = 15, threads = 2, heads = 8, d = 256, blocks = 5, feat = 32, ffn = 4;
  bool quick = false;
  std::string json_path, infer_b = "1,64", train_b = "64,256", sample_b = "1,64";
  ArgParser p("bench denoiser",
              "Times the PyTorch reference denoiser's architecture (ref_denoiser.py; docs/performance.md)\n"
              "built from caslayout's own layers: forward, training step (forward + MSE + backward + AdamW)\n"
              "and a DDIM sampling loop with and without cached context K/V. Same flags and JSON keys as the\n"
              "reference, for compare_denoiser.py --ours \"build/caslayout bench denoiser\" (docs/performance.md).");
  p.option("--d", &d, "D", "model width");
  p.option("--heads", &heads, "H", "attention heads");
  p.option("--blocks", &blocks, "K", "transformer blocks");
  p.option("--n", &n, "N", "scene tokens");
  p.option("--ctx", &ctx_tokens, "M", "floor-plan context tokens");
  p.option("--feat", &feat, "F", "per-token input/output features");
  p.option("--ffn", &ffn, "X", "feed-forward width multiplier");
  p.option("--steps", &steps, "S", "sampling steps");
  p.option("--threads", &threads, "T", "threads");
  // Which batch-1 path wins depends on whether the other core is free (docs/performance.md §5), so
  // by default the bench measures both and keeps the faster.
  std::string serial_arg = "auto";
  p.option("--serial-tokens", &serial_arg, "N|auto",
           "forwards over at most N scene tokens (batch x n) run on one thread (0: never; auto: time a "
           "batch-1 forward both ways first and keep the faster)");
  p.option("--infer-batches", &infer_b, "LIST", "batch sizes of the forward measurement");
  p.option("--train-batches", &train_b, "LIST", "batch sizes of the training-step measurement");
  p.option("--sample-batches", &sample_b, "LIST", "batch sizes of the sampling measurement");
  p.flag("--quick", &quick, "fewer repetitions");
  p.option("--json", &json_path, "FILE", "write the results as JSON (keys as ref_denoiser.py)");
  if (!p.parse(args)) return 0;
  for (auto [name, v] : {std::pair<const char*, int>{"--d", d}, {"--heads", heads}, {"--blocks", blocks},
                         {"--n", n}, {"--ctx", ctx_tokens}, {"--feat", feat}, {"--ffn", ffn},
                         {"--steps", steps}, {"--threads", threads}})
    if (v <= 0) throw UsageError(std::string("caslayout bench denoiser: ") + name + " must be positive");
  if (d % heads != 0) throw UsageError("caslayout bench denoiser: --heads must divide --d");
  const std::string cmd = "caslayout bench denoiser";
  auto ib = parse_int_list(infer_b, cmd, "--infer-batches", 1), tb = parse_int_list(train_b, cmd, "--train-batches", 1),
       sb = parse_int_list(sample_b, cmd, "--sample-batches", 1);
  set_num_threads(threads);
  int64_t serial_tokens = parse_serial_tokens(serial_arg);
  cfg.d = d, cfg.heads = heads, cfg.blocks = blocks, cfg.feat = feat, cfg.ffn_mult = ffn;
  cfg.serial_tokens = serial_tokens < 0 ? 0 : serial_tokens;

  const BenchShape sh{n, ctx_tokens, feat, d, steps, threads, quick};
  Rng rng(0);
  RefDenoiser model(cfg, rng);
  const int64_t nparam = model.num_parameters();
  std::printf("caslayout reference denoiser: %lld parameters (%.3f M), d=%d heads=%d blocks=%d n=%d ctx=%d "
              "feat=%d ffn=%d, %d threads\n",
              static_cast<long long>(nparam), nparam / 1e6, d, heads, blocks, n, ctx_tokens, feat, ffn, threads);
  nlohmann::json res;
  res["params"] = nparam;
  res["threads"] = threads;
  res["config"] = {{"d", d}, {"heads", heads}, {"blocks", blocks}, {"n", n}, {"ctx", ctx_tokens},
                   {"feat", feat}, {"ffn", ffn}, {"steps", steps}};

  // (i) forward latency
  model.eval();
  if (serial_tokens < 0) serial_tokens = calibrate_serial_tokens(model, sh, rng);
  res["serial_tokens"] = serial_tokens;
  res["infer"] = measure_forward(model, sh, ib, rng);
  // (ii) training step
  model.train();
  nn::ParamBuffer params(model.named_parameters());
  nn::AdamWConfig ocfg;
  ocfg.lr = 1e-4;
  ocfg.weight_decay = 0.01;  // as the reference
  nn::AdamW opt(params, ocfg);
  res["train"] = measure_training(model, params, opt, sh, tb, rng);
  // (iii) sampling loop
  model.eval();
  res["sample"] = measure_sampling(model, sh, sb, rng);
  PoolStats ps = pool_stats();
  res["pool"] = {{"fresh_bytes", ps.fresh_bytes}, {"peak_live_bytes", ps.peak_live_bytes}};
  if (!json_path.empty()) write_json_atomic(json_path, res);
  return 0;
}

}  // namespace
CL_COMMAND("bench denoiser", "the PyTorch reference denoiser's workload on caslayout's layers (compare_denoiser.py)",
           run_bench_denoiser);
}  // namespace caslayout::cli
