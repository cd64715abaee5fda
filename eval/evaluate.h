#pragma once
// The evaluator: every metric of docs/design/metrics.md of a generated room set against a
// real one, as one structured report (rows for the paper-style table, and the
// metrics.json document of §11). Set-level metrics (TKL, FD, KID, SCA, nearest-
// reference diversity) compare the two sets; per-layout metrics (IoU, R_out,
// R_walk, openings, compliance, within-group diversity) are computed on the
// generated set and, as a reference column, on the real set too. Run it with the
// real train split as "real" and the real test split as "generated" to get the
// floor a method cannot meaningfully beat (§11).
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "data/layout.h"
#include "data/vocab.h"
#include "eval/metric_bounds.h"
#include "eval/metric_openings.h"
#include "eval/metric_walk.h"
#include "eval/occupancy_features.h"
#include "eval/sca.h"
#include "relation/extract.h"

namespace caslayout::eval {

// "tkl", "iou", "out", "walk", "openings", "relations", "diversity", "fd", "kid", "sca".
const std::vector<std::string>& metric_names();
// "tkl,fd" -> {"tkl", "fd"}; "all" or "" -> every metric. Throws InputError
// naming the unknown entry and listing the valid ones.
std::vector<std::string> parse_metric_list(const std::string& list);

struct EvalConfig {
  std::vector<std::string> metrics;  // empty = all
  uint64_t seed = 1;                 // KID subsets
  int kid_subsets = 100;
  int kid_max_subset = 1000;
  int fd_dims = 64;  // PCA dims fitted on the real features
  ScaOptions sca;
  BoundsOptions bounds;
  WalkOptions walk;
  OpeningsOptions openings;
  OccupancyOptions occupancy;
  std::string sample_separator = "#";  // "<source uid>#<k>" names samples of one room
  bool reference_column = true;         // per-layout metrics on the real set too
  std::function<void(const std::string&)> log;  // progress lines; may be empty
};

struct EvalInputs {
  const std::vector<data::Room>* real = nullptr;
  const std::vector<data::Room>* gen = nullptr;
  const data::Vocab* vocab = nullptr;
  std::string real_source, gen_source;  // for the report header
  // Optional: the test-split part of `real` (docs/design/metrics.md §11: with train + test as
  // ground truth, also report FD, KID and TKL against the test split alone).
  const std::vector<data::Room>* real_test = nullptr;
  // Relation compliance (optional): the extractor, and for each generated room
  // its input graph (nullptr = none). With gen_graphs empty and gen_graphs_self
  // set, generated rooms are scored against their own extraction.
  const relation::RelationExtractor* extractor = nullptr;
  std::vector<const relation::RelationGraph*> gen_graphs;
  bool gen_graphs_self = false;
  std::string graphs_source;  // what gen_graphs came from, for the report
};

constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();

// One line of the table. Values are raw (fractions, nats); `scale` converts to
// the displayed unit (100 for %, 1e2 for TKL ×10², 1e3 for KID ×10³).
struct MetricRow {
  std::string key;    // "tkl", "iou_aabb", "r_walk_ps", "compliance_direction" ...
  std::string label;  // "TKL", "IoU (AABB)", ...
  std::string unit;   // "×10²", "%", ""
  double scale = 1;
  double gen = kNoValue, gen_std = kNoValue;  // generated set (std for SCA)
  double real = kNoValue;                     // reference: the real set itself
  bool substitute = false;                    // not the paper's extractor: never compare with its numbers
  std::string note;
};

struct EvalReport {
  std::string room_type;
  std::vector<MetricRow> rows;
  nlohmann::json json;  // metrics.json (format "caslayout-metrics", version 1)
};

// Throws InputError for empty sets or mixed room types.
EvalReport evaluate(const EvalInputs& in, const EvalConfig& cfg);

}  // namespace caslayout::eval
