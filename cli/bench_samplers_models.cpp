#include "cli/bench_samplers_models.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "cli/json_out.h"
#include "diffusion/sampler_spec.h"
#include "core/error.h"
#include "data/room_json.h"
#include "data/room_loader.h"
#include "eval/evaluate.h"
#include "infer/model_set.h"
#include "infer/pipeline.h"

namespace caslayout::cli {
namespace {

namespace fs = std::filesystem;

struct SamplerRun {
  std::string label;  // "unipc-15"
  diffusion::SamplerConfig config;
};

// "ddpm:1000,ddim:50,dpm++2m:25,unipc:15" -> presets with their step counts
// (sampler_preset also takes "dpmpp2m" for "dpm++2m").
std::vector<SamplerRun> parse_sampler_list(const std::string& text) {
  std::vector<SamplerRun> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    SamplerRun r;
    r.config = diffusion::parse_sampler_spec(item, "--samplers");
    r.label = item.substr(0, item.find(':')) + "-" + std::to_string(r.config.num_steps);
    out.push_back(r);
  }
  if (out.empty())
    throw InputError(SourceLoc{"", 0, 0, "--samplers"}, "expected at least one PRESET[:STEPS], found \"" + text + "\"");
  return out;
}

std::vector<data::Room> rooms_of_split(const std::vector<data::Room>& all, const std::string& split,
                                       const std::string& path) {
  std::vector<data::Room> out;
  for (const auto& r : all)
    if (r.split == split) out.push_back(r);
  if (out.empty())
    throw InputError(SourceLoc{path, 0, 0, ""}, "no rooms of split \"" + split + "\" (does the tree have split CSVs?)");
  std::sort(out.begin(), out.end(), [](const data::Room& a, const data::Room& b) { return a.uid < b.uid; });
  return out;
}

std::vector<infer::SceneRequest> make_requests(const std::vector<data::Room>& floors, int per_room) {
  std::vector<infer::SceneRequest> reqs;
  for (const auto& room : floors)
    for (int k = 0; k < per_room; ++k) {
      infer::SceneRequest q;
      q.uid = room.uid + "#" + std::to_string(k);
      q.room = room;
      q.room.objects.clear();  // only the floor plan and its elements are given
      q.floor_plan = true;
      q.add_objects = true;
      reqs.push_back(std::move(q));
    }
  return reqs;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string pad(const std::string& s, size_t w) {
  size_t n = 0;
  for (unsigned char c : s) n += (c & 0xC0) != 0x80;
  return s + std::string(n < w ? w - n : 0, ' ');
}

// The metrics of one sampler's rooms against the reference rooms.
eval::EvalReport score_rooms(const ModelsBenchOptions& o, const std::vector<std::string>& metrics, const SamplerRun& run,
                             const std::vector<data::Room>& reference, const std::vector<data::Room>& rooms,
                             const data::Vocab& vocab) {
  eval::EvalInputs in;
  in.real = &reference;
  in.gen = &rooms;
  in.vocab = &vocab;
  in.real_source = o.real + ":" + o.ref_split;
  in.gen_source = run.label;
  eval::EvalConfig cfg;
  cfg.metrics = metrics;
  cfg.seed = o.seed;
  cfg.sca.seeds = o.sca_seeds;
  cfg.reference_column = false;
  std::cerr << "bench samplers: " << run.label << ": scoring " << rooms.size() << " rooms\n";
  return eval::evaluate(in, cfg);
}

// Per stage: wall ms and network slots per scene of one pipeline run over `scenes` scenes.
nlohmann::json stage_timings_json(const infer::PipelineResult& r, size_t scenes) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& t : r.timings)
    out.push_back({{"stage", diffusion::stage_name(t.stage)},
                   {"ms_per_scene", 1000.0 * t.seconds / static_cast<double>(scenes)},
                   // Slots the network ran on per scene (n_max unless trimmed, infer/pipeline.h).
                   {"network_slots_per_scene", static_cast<double>(t.slots) / static_cast<double>(t.scenes)}});
  return out;
}

// ms per scene over the first `scenes` requests at batch 1 (and their stage timings).
double batch1_latency(const infer::ModelSet& models, const std::vector<infer::SceneRequest>& requests, int scenes,
                      const SamplerRun& run, infer::PipelineOptions po, nlohmann::json* stages) {
  std::vector<infer::SceneRequest> few(requests.begin(), requests.begin() + std::min<size_t>(scenes, requests.size()));
  po.batch = 1;
  std::cerr << "bench samplers: " << run.label << ": " << few.size() << " scenes at batch 1\n";
  const infer::PipelineResult r1 = infer::run_pipeline(models, few, po);
  *stages = stage_timings_json(r1, few.size());
  return 1000.0 * r1.seconds / static_cast<double>(few.size());
}

// Every metric row of a report: value, std (null when not finite), scale, substitute.
nlohmann::json metrics_json(const eval::EvalReport& rep) {
  nlohmann::json jm;
  for (const auto& row : rep.rows)
    jm[row.key] = {{"value", std::isfinite(row.gen) ? nlohmann::json(row.gen) : nlohmann::json(nullptr)},
                   {"std", std::isfinite(row.gen_std) ? nlohmann::json(row.gen_std) : nlohmann::json(nullptr)},
                   {"scale", row.scale},
                   {"substitute", row.substitute}};
  return jm;
}

// The table: one column per sampler, time rows first, then every metric row.
void print_sampler_table(const std::vector<std::pair<SamplerRun, eval::EvalReport>>& reports,
                         const std::vector<std::pair<double, double>>& times, int batch, std::ostream& os) {
  const size_t wl = 34, wc = 16;
  os << "\n" << pad("", wl);
  for (const auto& [run, rep] : reports) os << pad(run.label, wc);
  os << "\n" << std::string(wl + wc * reports.size(), '-') << "\n";
  os << pad("ms / scene, batch 1", wl);
  for (const auto& t : times) os << pad(std::isfinite(t.first) ? fmt("%.1f", t.first) : "n/a", wc);
  os << "\n" << pad("ms / scene, batch " + std::to_string(batch), wl);
  for (const auto& t : times) os << pad(fmt("%.2f", t.second), wc);
  os << "\n";
  for (size_t i = 0; i < reports.front().second.rows.size(); ++i) {
    const auto& r0 = reports.front().second.rows[i];
    os << pad(r0.label + (r0.substitute ? " *" : "") + (r0.unit.empty() ? "" : " [" + r0.unit + "]"), wl);
    for (const auto& [run, rep] : reports) {
      const auto& r = rep.rows[i];
      std::string cell = std::isfinite(r.gen) ? fmt("%.2f", r.gen * r.scale) : "n/a";
      if (std::isfinite(r.gen_std)) cell += " ± " + fmt("%.2f", r.gen_std * r.scale);
      os << pad(cell, wc);
    }
    os << "\n";
  }
  os << "* substitute metric (no pretrained network): comparable only within this tool\n";

}

}  // namespace

nlohmann::json run_models_bench(const ModelsBenchOptions& o, std::ostream& os) {
  if (o.real.empty()) throw InputError(SourceLoc{"", 0, 0, "--real"}, "--models needs --real TREE (floor plans and the reference rooms)");
  if (o.per_room < 1 || o.batch < 1 || o.batch1_scenes < 0 || o.rooms < 0)
    throw InputError(SourceLoc{"", 0, 0, "--per-room/--batch/--batch1-scenes/--rooms"}, "expected positive counts");
  const std::vector<SamplerRun> runs = parse_sampler_list(o.samplers);
  const std::vector<std::string> metrics = eval::parse_metric_list(o.metrics);
  if (!o.out_dir.empty()) {
    std::error_code ec;
    fs::create_directories(o.out_dir, ec);
    if (ec) throw InputError(SourceLoc{o.out_dir, 0, 0, "--out"}, "cannot create the directory: " + ec.message());
  }

  infer::LoadModelsOptions lo;
  lo.required = {diffusion::StageId::Type, diffusion::StageId::Property, diffusion::StageId::RelationLatent,
                 diffusion::StageId::Box};
  lo.require_vae = true;
  std::cerr << "bench samplers: loading the model set " << o.models_dir << "\n";
  const auto models = infer::ModelSet::load(o.models_dir, lo);

  data::LoadOptions dl;
  dl.room_type = models->room_type();
  std::cerr << "bench samplers: loading " << o.real << "\n";
  const std::vector<data::Room> all = data::load_rooms(o.real, dl);
  std::vector<data::Room> floors = rooms_of_split(all, o.floor_split, o.real);
  if (o.rooms > 0 && static_cast<size_t>(o.rooms) < floors.size()) floors.resize(o.rooms);
  const std::vector<data::Room> reference = rooms_of_split(all, o.ref_split, o.real);
  const std::vector<infer::SceneRequest> requests = make_requests(floors, o.per_room);

  os << "Sampler benchmark on " << models->room_type() << " (" << o.models_dir << "): " << floors.size()
     << " floor plans of split " << o.floor_split << " x " << o.per_room << " samples, scored against "
     << reference.size() << " rooms of split " << o.ref_split << "\n";

  nlohmann::json jruns = nlohmann::json::array();
  std::vector<std::pair<SamplerRun, eval::EvalReport>> reports;
  std::vector<std::pair<double, double>> times;  // ms per scene at batch 1, at batch B
  for (const auto& run : runs) {
    infer::PipelineOptions po;
    po.sampler = run.config;
    po.seed = o.seed;

    // Batch 1: the latency a user waits for one scene.
    double ms_b1 = std::nan("");
    nlohmann::json stages_b1 = nlohmann::json::array();
    if (o.batch1_scenes > 0) ms_b1 = batch1_latency(*models, requests, o.batch1_scenes, run, po, &stages_b1);

    // Batched: throughput, and the rooms the metrics score.
    po.batch = o.batch;
    std::cerr << "bench samplers: " << run.label << ": " << requests.size() << " scenes at batch " << o.batch << "\n";
    const infer::PipelineResult rb = infer::run_pipeline(*models, requests, po);
    const double ms_bb = 1000.0 * rb.seconds / static_cast<double>(requests.size());
    const nlohmann::json stages_bb = stage_timings_json(rb, requests.size());
    if (!o.out_dir.empty()) write_text_atomic(o.out_dir + "/" + run.label + ".json", data::rooms_to_document(rb.rooms, models->room_type()));

    eval::EvalReport rep = score_rooms(o, metrics, run, reference, rb.rooms, models->vocab());

    const nlohmann::json jm = metrics_json(rep);
    jruns.push_back({{"sampler", run.label},
                     {"config", diffusion::describe(run.config)},
                     {"ms_per_scene_batch1", std::isfinite(ms_b1) ? nlohmann::json(ms_b1) : nlohmann::json(nullptr)},
                     {"ms_per_scene_batched", ms_bb},
                     {"batch", o.batch},
                     {"stages_batch1", stages_b1},
                     {"stages_batched", stages_bb},
                     {"scenes", requests.size()},
                     {"metrics", jm}});
    times.emplace_back(ms_b1, ms_bb);
    reports.emplace_back(run, std::move(rep));
  }

  print_sampler_table(reports, times, o.batch, os);

  return {{"models", o.models_dir},
          {"room_type", models->room_type()},
          {"real", o.real},
          {"floor_split", o.floor_split},
          {"ref_split", o.ref_split},
          {"floor_plans", floors.size()},
          {"per_room", o.per_room},
          {"reference_rooms", reference.size()},
          {"seed", o.seed},
          {"runs", jruns}};
}

}  // namespace caslayout::cli
