#pragma once
// Sampled validation (docs/training.md, "Sampled metrics"): every
// logging.sample_every steps the trainer writes the EMA weights as an inference
// file and a SampledValidator samples layouts with them on a fixed set of val
// rooms and scores them. The trainer only knows this interface; the validators
// live above train/ and infer/ (monitor/), because they run the cascaded sampler
// and the eval/ metrics.
//
// This file also owns the metric names each task logs and which way is better,
// so that the config (logging.keep_best) can be checked before anything runs.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace caslayout::train {

struct SampleMetricInfo {
  std::string name;
  bool lower_is_better = true;
  bool has_reference = true;  // the real val rooms have a value (x0 errors have none)
  std::string what;           // one line for docs, errors and --help
};

// The metrics a task's sample lines carry, in log order; empty for an unknown task.
const std::vector<SampleMetricInfo>& sample_metrics_of(const std::string& task);
// The tasks that log `metric` ("" if none).
std::vector<std::string> tasks_logging(const std::string& metric);
// Which way `metric` is better (the same for every task that logs it); true for an
// unknown name.
bool sample_metric_lower_is_better(const std::string& metric);
// Every metric name of every task (sorted, unique), for error messages.
std::vector<std::string> all_sample_metric_names();

using Scores = std::vector<std::pair<std::string, double>>;

class SampledValidator {
 public:
  virtual ~SampledValidator() = default;
  // The same scores on the real val rooms themselves ("as good as real"); metrics
  // without a reference are left out.
  virtual Scores reference() = 0;
  // Scores of the weights in `inference_file` (a model.ckpt of this task). Must be
  // deterministic for a given file: fixed rooms, fixed seed.
  virtual Scores score(const std::string& inference_file) = 0;
  // "32 val rooms, unipc 15 steps, seed 1": for the progress line and the log.
  virtual std::string describe() const = 0;
};

// The best sampled score of a run (logging.keep_best). `offer` returns true when
// the score beats every earlier one (strictly), so the trainer writes best.ckpt.
class BestTracker {
 public:
  BestTracker() = default;
  BestTracker(std::string metric, bool lower_is_better) : metric_(std::move(metric)), lower_(lower_is_better) {}
  bool enabled() const { return !metric_.empty(); }
  const std::string& metric() const { return metric_; }
  // Scores without the metric, or with a non-finite value, are never best.
  bool offer(int64_t step, const Scores& scores);
  std::optional<int64_t> step() const { return step_; }
  double value() const { return value_; }
  // For the checkpoint header ({"metric", "value", "step", "lower_is_better"}, or
  // null before any score), and back at resume.
  nlohmann::json to_json() const;
  void restore(const nlohmann::json& j);

 private:
  std::string metric_;
  bool lower_ = true;
  std::optional<int64_t> step_;
  double value_ = 0;
};

}  // namespace caslayout::train
