#pragma once
// `caslayout bench samplers --models DIR --real TREE`: the paper's "time" table on
// trained models. Each sampler (preset and step count) generates layouts for the
// floor plans of a real split with the full cascade; the time per scene is measured
// at batch 1 and at a large batch, and the generated set is scored against the real
// reference split with eval::evaluate, so one table shows whether the fast samplers
// match DDPM-1000 and at what cost.
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

namespace caslayout::cli {

struct ModelsBenchOptions {
  std::string models_dir;
  std::string real = "";             // PATH (an ATISS tree or any load_rooms input)
  std::string floor_split = "test";  // floor plans come from this split
  std::string ref_split = "train";   // generated rooms are scored against this split
  std::string samplers = "ddpm:1000,ddim:50,dpm++2m:25,unipc:15";  // preset:steps, ...
  int rooms = 0;                     // floor plans used (0 = every room of floor_split)
  int per_room = 1;                  // samples per floor plan
  int batch = 64;                    // the batched run (throughput and the metrics)
  int batch1_scenes = 3;             // scenes timed one at a time
  std::string metrics = "tkl,fd,kid,sca,iou,out,walk,diversity";
  int sca_seeds = 10;
  uint64_t seed = 1;
  std::string out_dir;  // "" = do not keep the generated rooms; else one JSON per sampler
};

// Runs the benchmark, prints the table to `os` (progress on stderr) and returns the
// JSON section. Throws InputError for bad options, models or data.
nlohmann::json run_models_bench(const ModelsBenchOptions& o, std::ostream& os);

}  // namespace caslayout::cli
