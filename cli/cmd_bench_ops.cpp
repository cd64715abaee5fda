// `caslayout bench ops`: throughput of the framework's core ops beside plain
// Eigen calls of the same shapes, in the same run (docs/design/performance.md §2, issue 2 item 6).
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <nlohmann/json.hpp>

#include "cli/args.h"
#include "cli/bench_eigen_baseline.h"
#include "cli/command.h"
#include "cli/json_out.h"
#include "core/grad_check.h"
#include "core/ops/attention.h"
#include "core/ops/gemm_kernels.h"
#include "core/ops/layer_norm.h"
#include "core/ops/matmul.h"
#include "core/parallel.h"
#include "core/timer.h"
#include "nn/adamw.h"
#include "nn/param_buffer.h"

namespace caslayout::cli {
namespace {

struct Row {
  std::string group, shape;
  double flops = 0;  // per call (0: report ms only)
  double bytes = 0;  // per call, for memory-bound ops
  TimingResult ours, eigen;
};

double budget_s = 1.0;
int repeats = 15;
double peak_gflops = 0;  // the CPU's FMA peak on the bench's threads (0: not measured)

// The FMA peak of `threads` threads: each runs the register-only FMA loop at the
// vector width of the kernel level in use (gemm_kernels::fma_loop) at the same time; the best
// of several rounds, as GFLOP/s of all threads together. 0 without SIMD kernels.
double measure_fma_peak(int threads) {
  constexpr int64_t kIterations = 10000000;  // ~30-60 ms per round
  double best = 0;
  // Round 0 only warms up: it lets the cores reach their clock under vector load.
  for (int round = 0; round < 6; ++round) {
    std::vector<double> flops(static_cast<size_t>(threads), 0.0);
    Stopwatch sw;
    parallel_for(threads, 1, [&](int64_t lo, int64_t hi) {
      for (int64_t t = lo; t < hi; ++t) flops[static_cast<size_t>(t)] = gemm_kernels::fma_loop(kIterations);
    });
    const double s = sw.seconds();
    double total = 0;
    for (double f : flops) total += f;
    if (round > 0) best = std::max(best, total / s * 1e-9);
  }
  return best;
}

// Our GFLOP/s as a fraction of the FMA peak, for the GEMM rows ("" otherwise).
std::string peak_share(const Row& r) {
  if (r.flops <= 0 || peak_gflops <= 0) return "";
  char buf[16];
  std::snprintf(buf, sizeof(buf), "%.0f%%", 100.0 * r.flops / r.ours.median_s * 1e-9 / peak_gflops);
  return buf;
}

void print_row(const Row& r) {
  auto rate = [&](const TimingResult& t) {
    return r.flops > 0 ? r.flops / t.median_s * 1e-9 : r.bytes / t.median_s * 1e-9;
  };
  std::printf("%-22s %-26s %9.3f %8.1f %5s %9.3f %8.1f %6.2f\n", r.group.c_str(), r.shape.c_str(),
              r.ours.median_s * 1e3, rate(r.ours), peak_share(r).c_str(), r.eigen.median_s * 1e3, rate(r.eigen),
              r.eigen.median_s / r.ours.median_s);
  std::fflush(stdout);
}

Tensor rnd(const Shape& s, Rng& rng) { return random_tensor(s, rng); }

// Linear forward and backward (dx and dW GEMMs + bias) against Eigen's own
// threaded GEMM on the same shapes.
void bench_linear(int64_t M, int64_t d, Rng& rng, std::vector<Row>& rows) {
  Var x(rnd({M, d}, rng), true), w(rnd({d, d}, rng), true), b(rnd({d}, rng), true);
  Tensor seed = rnd({M, d}, rng);
  Tensor ey({M, d}), edx({M, d}), edw({d, d});
  const std::string shape = "M=" + std::to_string(M) + " d=" + std::to_string(d);
  Row fwd{"linear.forward", shape, 2.0 * M * d * d, 0, {}, {}};
  fwd.ours = time_median([&] { NoGradGuard ng; linear(x, w, b); }, 2, repeats, budget_s);
  fwd.eigen = time_median([&] { eigen_baseline::gemm_xwt(x.value().data(), w.value().data(), ey.data(), M, d, d); },
                          2, repeats, budget_s);
  print_row(fwd);
  rows.push_back(fwd);
  Row bwd{"linear.backward", shape, 4.0 * M * d * d, 0, {}, {}};
  Var y = linear(x, w, b);
  bwd.ours = time_median([&] { y.backward(seed, /*retain_graph=*/true); }, 2, repeats, budget_s);
  bwd.eigen = time_median(
      [&] {
        eigen_baseline::gemm_dx(seed.data(), w.value().data(), edx.data(), M, d, d);
        eigen_baseline::gemm_dw(seed.data(), x.value().data(), edw.data(), M, d, d);
      },
      2, repeats, budget_s);
  print_row(bwd);
  rows.push_back(bwd);
}

// Batch-1 linear forward (the reference denoiser at one scene: M = 32 token rows,
// 64 for the context K/V): x·Wᵀ with W cycled over 8 copies, so that, as in a
// real forward over 21 MB of weights, W is not already in L1/L2 at each call.
void bench_linear_b1(int64_t M, int64_t in, int64_t out, Rng& rng, std::vector<Row>& rows) {
  constexpr int kCopies = 8;
  Var x(rnd({M, in}, rng)), b(rnd({out}, rng));
  std::vector<Var> ws;
  for (int i = 0; i < kCopies; ++i) ws.emplace_back(rnd({out, in}, rng));
  Tensor ey({M, out});
  Row r{"linear.forward.b1", "M=" + std::to_string(M) + " " + std::to_string(in) + "->" + std::to_string(out),
        2.0 * M * in * out, 0, {}, {}};
  int i = 0;
  r.ours = time_median([&] { NoGradGuard ng; linear(x, ws[static_cast<size_t>(i++ % kCopies)], b); }, 8,
                       repeats * 8, budget_s);
  i = 0;
  r.eigen = time_median([&] {
    eigen_baseline::gemm_xwt(x.value().data(), ws[static_cast<size_t>(i++ % kCopies)].value().data(), ey.data(), M,
                             out, in);
  }, 8, repeats * 8, budget_s);
  print_row(r);
  rows.push_back(r);
}

// Every linear shape of a batch-1 denoiser forward (fused QKV, out/Q projections,
// context K/V, FFN in and out).
void bench_linear_b1_shapes(bool quick, Rng& rng, std::vector<Row>& rows) {
  const int64_t b1[][3] = {{32, 256, 768}, {32, 256, 256}, {64, 256, 512}, {32, 256, 1024}, {32, 1024, 256}};
  for (auto& s : b1)
    if (!quick || s[2] == 768) bench_linear_b1(s[0], s[1], s[2], rng, rows);
}

// Attention-sized batched products: (B·H) × [32×32]·[32×64] (docs/design/performance.md §2).
void bench_bmm(Rng& rng, std::vector<Row>& rows) {
  const int64_t batch = 64 * 8, m = 32, k = 32, n = 64;
  Var a(rnd({batch, m, k}, rng)), bb(rnd({batch, k, n}, rng));
  Tensor c({batch, m, n});
  Row r{"bmm", "512 x [32x32]x[32x64]", 2.0 * batch * m * k * n, 0, {}, {}};
  r.ours = time_median([&] { NoGradGuard ng; bmm(a, bb); }, 3, repeats * 4, budget_s);
  r.eigen = time_median([&] { eigen_baseline::batched(a.value().data(), bb.value().data(), c.data(), batch, m, k, n); },
                        3, repeats * 4, budget_s);
  print_row(r);
  rows.push_back(r);
}

// Fused attention forward + backward, cross-attention shape of the reference
// denoiser: B=64, N=32 queries, M=64 keys, 8 heads × 32.
void bench_attention(Rng& rng, std::vector<Row>& rows) {
  const int64_t B = 64, N = 32, M = 64, H = 8, D = 32, C = H * D;
  Var q(rnd({B, N, C}, rng), true), k(rnd({B, M, C}, rng), true), v(rnd({B, M, C}, rng), true);
  Tensor dout = rnd({B, N, C}, rng), out({B, N, C}), dq({B, N, C}), dk({B, M, C}), dv({B, M, C});
  // QKᵀ, PV forward; dP, dV, dQ, dK backward: 6 products of 2·N·M·D per (b, h).
  Row r{"attention.fwd+bwd", "B=64 N=32 M=64 H=8 D=32", 6.0 * 2 * B * H * N * M * D, 0, {}, {}};
  r.ours = time_median([&] {
    Var o = attention(q, k, v, static_cast<int>(H));
    o.backward(dout);
  }, 3, repeats * 2, budget_s);
  r.eigen = time_median([&] {
    eigen_baseline::attention_fwd_bwd(q.value().data(), k.value().data(), v.value().data(), dout.data(),
                                      out.data(), dq.data(), dk.data(), dv.data(), B, N, M, H, D);
  }, 3, repeats * 2, budget_s);
  print_row(r);
  rows.push_back(r);
}

// Layer norm with affine over 64·32 rows of width 256 (memory-bound: GB/s).
void bench_layer_norm(Rng& rng, std::vector<Row>& rows) {
  const int64_t R = 64 * 32, C = 256;
  Var x(rnd({R, C}, rng)), g(rnd({C}, rng)), b(rnd({C}, rng));
  Tensor y({R, C});
  Row r{"layer_norm.forward", "R=2048 C=256", 0, 2.0 * R * C * 4, {}, {}};
  r.ours = time_median([&] { NoGradGuard ng; layer_norm(x, g, b); }, 3, repeats * 4, budget_s);
  r.eigen = time_median([&] { eigen_baseline::layer_norm(x.value().data(), g.value().data(), b.value().data(), y.data(), R, C); },
                        3, repeats * 4, budget_s);
  print_row(r);
  rows.push_back(r);
}

// AdamW step over 5.4 M parameters (the reference denoiser's size).
void bench_adamw(Rng& rng, std::vector<Row>& rows) {
  const int64_t n = 5418528;
  nn::AdamWConfig cfg;
  cfg.lr = 1e-4;
  cfg.weight_decay = 0.02;
  nn::ParamBuffer params({{"p", Var(rnd({n}, rng), true)}});
  params.grads().copy_from(rnd({n}, rng));
  nn::AdamW opt(params, cfg);
  Tensor ep = rnd({n}, rng), eg = rnd({n}, rng), em = Tensor::zeros({n}), ev = Tensor::zeros({n});
  int step = 0;
  // p, g, m, v read and p, m, v written: 7 floats of traffic per parameter.
  Row r{"adamw.step", "5.4 M params", 0, 7.0 * 4 * n, {}, {}};
  r.ours = time_median([&] { opt.step(); }, 3, repeats * 2, budget_s);
  r.eigen = time_median([&] { eigen_baseline::adamw(ep.data(), eg.data(), em.data(), ev.data(), n, 1e-4f, 0.9f, 0.999f, 1e-8f, 0.02f, ++step); },
                        3, repeats * 2, budget_s);
  print_row(r);
  rows.push_back(r);
}

// The acceptance figures (median ratio over the linear shapes, the AdamW step)
// and, with --json, every row.
void report_bench_ops(const std::vector<Row>& rows, int threads, const std::string& json_path) {
  std::vector<double> fr, br;
  for (const auto& r : rows) {
    if (r.group == "linear.forward") fr.push_back(r.eigen.median_s / r.ours.median_s);
    if (r.group == "linear.backward") br.push_back(r.eigen.median_s / r.ours.median_s);
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
  };
  const double adamw_ms = !rows.empty() && rows.back().group == "adamw.step" ? rows.back().ours.median_s * 1e3 : 0.0;
  std::printf("\nsummary: linear forward median ratio %.3f, linear backward median ratio %.3f "
              "(target >= 0.90); adamw step %.2f ms over 5.4 M params (target <= 6 ms)\n",
              median(fr), median(br), adamw_ms);
  if (!json_path.empty()) {
    nlohmann::json j;
    j["threads"] = threads;
    j["gemm_kernels"] = gemm_kernels::level_name();
    j["fma_peak_gflops"] = peak_gflops;
    for (const auto& r : rows) {
      nlohmann::json row = {{"op", r.group}, {"shape", r.shape}, {"ours_median_s", r.ours.median_s},
                            {"eigen_median_s", r.eigen.median_s}, {"flops", r.flops}, {"bytes", r.bytes},
                            {"ratio", r.eigen.median_s / r.ours.median_s}};
      if (r.flops > 0 && peak_gflops > 0) row["peak_fraction"] = r.flops / r.ours.median_s * 1e-9 / peak_gflops;
      j["rows"].push_back(row);
    }
    j["summary"] = {{"linear_forward_median_ratio", median(fr)},
                    {"linear_backward_median_ratio", median(br)},
                    {"adamw_step_ms", adamw_ms}};
    write_json_atomic(json_path, j);
  }
}

int run_bench_ops(const std::vector<std::string>& args) {
  std::string json_path;
  int threads = 2;
  bool quick = false;
  std::string only;
  ArgParser p("bench ops",
              "Measures the framework's core ops (linear forward/backward GEMMs, batch-1 linear forwards,\n"
              "attention-sized batched products, fused attention, layer norm, AdamW) beside plain Eigen calls\n"
              "of the same shapes in the same run. Plain Eigen uses its own OpenMP threading; ours uses\n"
              "caslayout's kernels (the AVX-512 or AVX2 GEMM the CPU runs, or Eigen; CASLAYOUT_KERNELS\n"
              "picks one), split over threads by caslayout. First measures the CPU's FMA peak on the same\n"
              "threads; peak = our GFLOP/s as a share of it. ratio = eigen time / our time (> 1: we are faster).");
  p.option("--json", &json_path, "FILE", "also write the results as JSON (atomically)");
  p.option("--threads", &threads, "N", "threads for both sides");
  p.flag("--quick", &quick, "one shape per group and fewer repeats (smoke test)");
  p.option("--only", &only, "GROUPS",
           "comma-separated groups to run: linear, b1, bmm, attention, layer_norm, adamw (default: all)");
  if (!p.parse(args)) return 0;
  if (threads < 1) throw UsageError("caslayout bench ops: --threads must be >= 1");
  set_num_threads(threads);
  eigen_baseline::set_threads(threads);
  if (quick) budget_s = 0.2, repeats = 5;

  Rng rng(2024);
  std::vector<Row> rows;
  peak_gflops = measure_fma_peak(threads);
  std::printf("gemm kernels: %s; FMA peak (%d-lane FMA loop, %d thread%s): %.1f GFLOP/s\n",
              gemm_kernels::level_name(), gemm_kernels::fma_lanes(), threads, threads == 1 ? "" : "s", peak_gflops);
  std::printf("%-22s %-26s %9s %8s %5s %9s %8s %6s\n", "op", "shape", "ours ms", "GF/s", "peak", "eigen ms", "GF/s",
              "ratio");
  std::vector<int64_t> ds = quick ? std::vector<int64_t>{256} : std::vector<int64_t>{128, 256, 512};
  std::vector<int64_t> ms = quick ? std::vector<int64_t>{2048} : std::vector<int64_t>{1024, 2048, 4096, 8192};
  std::istringstream groups(only);
  for (std::string g; std::getline(groups, g, ',');)
    if (g != "linear" && g != "b1" && g != "bmm" && g != "attention" && g != "layer_norm" && g != "adamw")
      throw UsageError("caslayout bench ops: --only: unknown group '" + g + "'");
  const auto runs = [&](const std::string& group) {
    return only.empty() || ("," + only + ",").find("," + group + ",") != std::string::npos;
  };
  if (runs("linear"))
    for (int64_t d : ds)
      for (int64_t m : ms) bench_linear(m, d, rng, rows);
  if (runs("b1")) bench_linear_b1_shapes(quick, rng, rows);
  if (runs("bmm")) bench_bmm(rng, rows);
  if (runs("attention")) bench_attention(rng, rows);
  if (runs("layer_norm")) bench_layer_norm(rng, rows);
  if (runs("adamw")) bench_adamw(rng, rows);
  report_bench_ops(rows, threads, json_path);
  return 0;
}

}  // namespace
CL_COMMAND("bench ops", "throughput of the core ops beside plain Eigen (GEMM, attention, LN, AdamW)",
           run_bench_ops);
}  // namespace caslayout::cli
