#pragma once
// The reports `caslayout sample ...` prints to stderr after sampling: the
// compliance of graph-conditioned samples with their input graphs, and the
// per-stage timing summary. Kept apart from cmd_sample.cpp so that the command
// reads as flags -> inputs -> pipeline -> outputs.
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "infer/pipeline.h"
#include "infer/tasks.h"
#include "relation/extract.h"

namespace caslayout::cli {

// Per report row (and "overall"): satisfied / total edges of the samples against their
// requests' graphs, printed as a table; returned as {"row": {satisfied, total, rate}}.
nlohmann::json report_compliance(const std::vector<infer::SceneRequest>& requests, const infer::PipelineResult& res,
                                 const relation::RelationExtractor& extractor);

// What the timing lines say of the run besides the pipeline's result.
struct RunSummary {
  infer::Task task = infer::Task::Generate;
  size_t scenes = 0;
  size_t files = 0;  // files written
  std::string out_dir;
};

// Objects per scene, the wall time per scene and per stage, ties, refinement and guidance.
void report_timings(const RunSummary& run, const infer::PipelineOptions& po, const infer::PipelineResult& res);

}  // namespace caslayout::cli
