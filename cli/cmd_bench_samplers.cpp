// `caslayout bench samplers --gaussian [--json FILE]`: the closed-form Gaussian test
// bed of docs/design/samplers.md §9 for every sampler and step count (measured beside the doc's
// reference values) and each sampler's own cost per step, model excluded.
//
// Modes are selected by flags parsed in one place (BenchSamplersOptions); each mode
// is one function returning its JSON section, so further modes (e.g. trained models
// on real data) slot in beside run_gaussian_mode.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli/args.h"
#include "cli/bench_samplers_models.h"
#include "cli/command.h"
#include "cli/json_out.h"
#include "core/parallel.h"
#include "diffusion/sampler_bench.h"

namespace caslayout::cli {
namespace {

struct BenchSamplersOptions {
  bool gaussian = false;
  std::string json_path;
  int batch = 64, slots = 32, dims = 40;  // the state timed for the cost per step
  int repeats = 3;
  double forward_ms = 0;  // optional: express the cost as a share of a denoiser forward
  int threads = 0;        // 0 = all cores
  int seed = 1;
  ModelsBenchOptions models;  // the trained-model mode (--models)
};

const char* kCommand = "bench samplers";

// Returns false when --help was printed.
bool parse_options(const std::vector<std::string>& args, BenchSamplersOptions* o) {
  ArgParser p(kCommand,
              "Benchmarks the samplers. --gaussian: the exactly solvable Gaussian test bed of "
              "docs/design/samplers.md §9\n"
              "(Tables A-D: relative variance errors, discretisation errors and orders, each "
              "beside the doc's\n"
              "reference value) and the sampler's own cost per step on a float state of batch x "
              "slots x dims\n"
              "values (model time excluded).");
  p.flag("--gaussian", &o->gaussian,
         "run the closed-form Gaussian test bed and the cost-per-step timing");
  p.option("--json", &o->json_path, "FILE", "also write the results as JSON (atomically)");
  p.option("--batch", &o->batch, "B", "batch of the timed state");
  p.option("--slots", &o->slots, "N", "slots per sample of the timed state");
  p.option("--dims", &o->dims, "D", "values per slot of the timed state");
  p.option("--repeats", &o->repeats, "R",
           "minimum timed runs per sampler (at least 200 steps are timed)");
  p.option("--forward-ms", &o->forward_ms, "MS",
           "time of one denoiser forward at this batch; if given, costs are also printed as a "
           "share of it");
  ModelsBenchOptions& m = o->models;
  p.option("--models", &m.models_dir, "DIR",
           "trained-model mode: a model set (models/<room> or a `caslayout train --out` directory); "
           "generates layouts for the floor plans of --real with each sampler, times them and scores "
           "them (the paper's \"time\" table)");
  p.option("--real", &m.real, "PATH", "trained-model mode: rooms with splits (an ATISS tree)");
  p.option("--floor-split", &m.floor_split, "SPLIT", "split whose floor plans are used");
  p.option("--ref-split", &m.ref_split, "SPLIT", "split the generated rooms are scored against");
  p.option("--samplers", &m.samplers, "LIST", "PRESET[:STEPS],... (presets: caslayout sample --help)");
  p.option("--rooms", &m.rooms, "N", "floor plans used (0 = the whole split)");
  p.option("--per-room", &m.per_room, "K", "samples per floor plan");
  p.option("--scene-batch", &m.batch, "B", "batch of the batched run (throughput, metrics)");
  p.option("--batch1-scenes", &m.batch1_scenes, "N", "scenes timed one at a time (0 = skip)");
  p.option("--metrics", &m.metrics, "LIST", "metrics of caslayout eval (comma-separated, or all)");
  p.option("--sca-seeds", &m.sca_seeds, "N", "SCA classifier seeds");
  p.option("--out", &m.out_dir, "DIR", "keep the generated rooms: DIR/<sampler>.json (caslayout eval reads them)");
  p.option("--seed", &o->seed, "S", "seed of the generated samples and of the metrics");
  p.option("--threads", &o->threads, "N", "worker threads (0 = all cores)");
  p.epilog(
      "examples:\n  caslayout bench samplers --gaussian --json samplers.json\n"
      "  caslayout bench samplers --models models/bedroom --real samples/ssr3dfront/bedroom "
      "--json time.json");
  if (!p.parse(args)) return false;
  for (auto [name, v] : {std::pair<const char*, int>{"--batch", o->batch},
                         {"--slots", o->slots},
                         {"--dims", o->dims},
                         {"--repeats", o->repeats}})
    if (v < 1)
      throw UsageError(std::string("caslayout bench samplers: ") + name +
                       " expects a positive integer, got " + std::to_string(v));
  if (o->forward_ms < 0 || !std::isfinite(o->forward_ms))
    throw UsageError(
        "caslayout bench samplers: --forward-ms expects a positive number of milliseconds");
  m.seed = static_cast<uint64_t>(o->seed);
  if (o->threads < 0) throw UsageError("caslayout bench samplers: --threads expects a count >= 0");
  if (!o->gaussian && o->models.models_dir.empty())
    throw UsageError(
        "caslayout bench samplers: no mode selected; use --gaussian (closed-form Gaussian test bed "
        "and cost per step) or --models DIR --real TREE (trained models)");
  return true;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

void print_table(const diffusion::BenchTable& t, std::ostream& os) {
  os << "\nTable " << t.id << ": " << t.title
     << "\n  cells: measured [docs/design/samplers.md]   quantity: " << t.quantity << "\n";
  if (t.rows.empty()) return;
  size_t width = 8;
  for (const auto& r : t.rows) width = std::max(width, r.sampler.size());
  os << "  " << std::string(width, ' ');
  for (const auto& c : t.rows.front().cells) {
    std::string head = c.column;
    os << "  " << head << std::string(head.size() < 22 ? 22 - head.size() : 0, ' ');
  }
  if (t.rows.front().has_order) os << "  order [doc]";
  os << "\n";
  for (const auto& r : t.rows) {
    os << "  " << r.sampler << std::string(width - r.sampler.size(), ' ');
    for (const auto& c : r.cells) {
      std::string cell = fmt("%+.3e", c.measured);
      cell += c.has_reference ? " [" + fmt("%+.3e", c.reference) + "]" : std::string(12, ' ');
      os << "  " << cell;
    }
    if (r.has_order)
      os << "  " << fmt("%.2f", r.order) << " [" << fmt("%.2f", r.order_reference) << "]";
    os << "\n";
  }
  os << "  max |measured - reference| = " << fmt("%.2e", t.max_abs_diff()) << "\n";
}

nlohmann::json table_json(const diffusion::BenchTable& t) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : t.rows) {
    nlohmann::json cells = nlohmann::json::array();
    for (const auto& c : r.cells) {
      nlohmann::json cell = {{"column", c.column}, {"measured", c.measured}};
      if (c.has_reference) cell["reference"] = c.reference, cell["reference_half_ulp"] = c.half_ulp;
      cells.push_back(cell);
    }
    nlohmann::json row = {{"sampler", r.sampler}, {"cells", cells}};
    if (r.has_order) row["order"] = r.order, row["order_reference"] = r.order_reference;
    rows.push_back(row);
  }
  return {{"id", t.id},
          {"title", t.title},
          {"quantity", t.quantity},
          {"max_abs_diff", t.max_abs_diff()},
          {"rows", rows}};
}

// The Gaussian mode: tables of docs/design/samplers.md §9 and the cost per step.
nlohmann::json run_gaussian_mode(const BenchSamplersOptions& o, std::ostream& os) {
  std::cerr
      << "bench samplers: computing the docs/design/samplers.md 9.3 tables (exact Gaussian test bed)...\n";
  const std::vector<diffusion::BenchTable> tables = diffusion::gaussian_error_tables();
  os << "Gaussian test bed (docs/design/samplers.md §9): data N(1, s^2) per coordinate, exact model, double "
        "precision.\n";
  nlohmann::json jt = nlohmann::json::array();
  for (const auto& t : tables) {
    print_table(t, os);
    jt.push_back(table_json(t));
  }

  std::cerr << "bench samplers: timing each sampler on a " << o.batch << " x " << o.slots << " x "
            << o.dims << " float state...\n";
  const auto costs = diffusion::sampler_step_costs(o.batch, o.slots, o.dims, o.repeats);
  os << "\nSampler cost per step (float state " << o.batch << " x " << o.slots << " x " << o.dims
     << " = " << size_t(o.batch) * o.slots * o.dims << " values; model excluded; median step)\n";
  os << "  sampler        evals   us/step   of which normals";
  if (o.forward_ms > 0) os << "   share of a " << o.forward_ms << " ms forward";
  os << "\n";
  nlohmann::json jc = nlohmann::json::array();
  for (const auto& c : costs) {
    os << "  " << c.sampler << std::string(c.sampler.size() < 13 ? 13 - c.sampler.size() : 0, ' ')
       << "  " << fmt("%5.0f", c.steps) << "  " << fmt("%8.1f", c.us_per_step) << "   "
       << fmt("%8.1f", c.noise_us_per_step);
    if (o.forward_ms > 0)
      os << "           " << fmt("%.2f %%", 100 * c.us_per_step / (1000 * o.forward_ms));
    os << "\n";
    nlohmann::json e = {{"sampler", c.sampler},
                        {"evaluations", c.steps},
                        {"us_per_step", c.us_per_step},
                        {"noise_us_per_step", c.noise_us_per_step}};
    if (o.forward_ms > 0) e["share_of_forward"] = c.us_per_step / (1000 * o.forward_ms);
    jc.push_back(e);
  }
  return {{"tables", jt},
          {"step_cost",
           {{"state", {o.batch, o.slots, o.dims}}, {"repeats", o.repeats}, {"samplers", jc}}}};
}

int run_bench_samplers(const std::vector<std::string>& args) {
  BenchSamplersOptions o;
  if (!parse_options(args, &o)) return 0;
  nlohmann::json out;
  if (o.threads > 0) set_num_threads(o.threads);
  if (o.gaussian) out["gaussian"] = run_gaussian_mode(o, std::cout);
  if (!o.models.models_dir.empty()) out["models"] = run_models_bench(o.models, std::cout);
  if (!o.json_path.empty()) {
    write_json_atomic(o.json_path, out);
    std::cerr << "bench samplers: wrote " << o.json_path << "\n";
  }
  return 0;
}

}  // namespace
CL_COMMAND("bench samplers", "sampler error tables (docs/design/samplers.md §9) and cost per step",
           run_bench_samplers);
}  // namespace caslayout::cli
