#include "train/sample_metrics.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace caslayout::train {

namespace {

// Placement metrics of a layout the box stage decoded (eval/: docs/design/metrics.md §5-§7).
std::vector<SampleMetricInfo> layout_metrics() {
  return {{"r_out", true, true, "fraction of objects outside the floor (R_out, exact polygon test)"},
          {"iou_aabb", true, true, "mean pairwise IoU of the objects' axis-aligned boxes per room"},
          {"r_walk", false, true, "walkable share of the free floor (R_walk, 0.5 m wide paths)"},
          {"layout_error", true, true, "r_out + 10 iou_aabb + (1 - r_walk): one number for keep_best"},
          {"wall_contact", false, true,
           "share of the objects below 1.5 m standing within 5 cm of a wall (real bedrooms about 0.6)"}};
}

std::vector<SampleMetricInfo> x0_metrics() {
  return {{"x0_trans_t100", true, false, "mean |x0^ - x0| of the translations at t = 100 (normalised units)"},
          {"x0_trans_t300", true, false, "the same at t = 300"},
          {"x0_trans_t600", true, false, "the same at t = 600"}};
}

const SampleMetricInfo kEdgeAcc{"edge_acc", false, false,
                                "relation VAE: val edge accuracy (all categories pooled, slot seed 1)"};

const std::map<std::string, std::vector<SampleMetricInfo>>& table() {
  static const std::map<std::string, std::vector<SampleMetricInfo>> t = [] {
    std::map<std::string, std::vector<SampleMetricInfo>> m;
    m["type"] = {{"tkl", true, true, "KL(train class frequencies || sampled), nats"},
                 {"objects_per_room", false, true, "objects per sampled room"},
                 {"objects_error", true, true, "|objects per room / the train rooms' - 1|"},
                 {"count_kl", true, true,
                  "per class KL(train rooms' 0/1/2/3+ counts || sampled), weighted by class frequency, nats "
                  "(docs/design/metrics.md §3b)"}};
    m["property"] = {{"size_error", true, true,
                      "mean over objects of the distance |ln s - ln s'| (averaged over the 3 half extents) to the "
                      "nearest train object s' of the same class"},
                     {"size_shift", true, true,
                      "per class |median ln s - the train class's median ln s| (mean of the 3 half extents), "
                      "averaged over the sampled objects' classes"}};
    std::vector<SampleMetricInfo> box = layout_metrics();
    for (const auto& x : x0_metrics()) box.push_back(x);
    m["box"] = box;
    box.push_back(kEdgeAcc);
    m["cotrain"] = box;
    m["relation_latent"] = layout_metrics();
    m["vae"] = {kEdgeAcc};
    return m;
  }();
  return t;
}

}  // namespace

const std::vector<SampleMetricInfo>& sample_metrics_of(const std::string& task) {
  static const std::vector<SampleMetricInfo> none;
  const auto it = table().find(task);
  return it == table().end() ? none : it->second;
}

std::vector<std::string> tasks_logging(const std::string& metric) {
  std::vector<std::string> out;
  for (const auto& [task, ms] : table())
    for (const auto& m : ms)
      if (m.name == metric) out.push_back(task);
  return out;
}

bool sample_metric_lower_is_better(const std::string& metric) {
  for (const auto& [task, ms] : table())
    for (const auto& m : ms)
      if (m.name == metric) return m.lower_is_better;
  return true;
}

std::vector<std::string> all_sample_metric_names() {
  std::vector<std::string> out;
  for (const auto& [task, ms] : table())
    for (const auto& m : ms) out.push_back(m.name);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

bool BestTracker::offer(int64_t step, const Scores& scores) {
  if (!enabled()) return false;
  for (const auto& [name, v] : scores) {
    if (name != metric_ || !std::isfinite(v)) continue;
    const bool better = !step_ || (lower_ ? v < value_ : v > value_);
    if (!better) return false;
    step_ = step;
    value_ = v;
    return true;
  }
  return false;
}

nlohmann::json BestTracker::to_json() const {
  if (!step_) return nullptr;
  return {{"metric", metric_}, {"value", value_}, {"step", *step_}, {"lower_is_better", lower_}};
}

void BestTracker::restore(const nlohmann::json& j) {
  if (!j.is_object() || j.value("metric", std::string()) != metric_) return;  // another metric: start afresh
  step_ = j.at("step").get<int64_t>();
  value_ = j.at("value").get<double>();
}

}  // namespace caslayout::train
