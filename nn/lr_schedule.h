#pragma once
// Learning-rate schedules, as a pure function of the step (so a resumed run
// needs only the step count to continue the schedule exactly).
//   Constant      lr = base
//   LinearWarmup  lr = base·(s + 1)/warmup for s < warmup, then base
//   Cosine        the same warm-up, then min + (base − min)·½(1 + cos(π·u)),
//                 u = (s − warmup)/(total − warmup) clamped to [0, 1]; with
//                 warm restarts R1 < R2 < ..., step s uses total = the first
//                 Rk above s (a cycle ending at min at Rk), or total_steps past
//                 the last: at each Rk the longer cosine resumes at its u(Rk),
//                 as when a finished Rk-step run is resumed with more steps.
// On top of any shape, decay_per_epoch (docs/design/cascade.md §7's literal reading of
// "decays by 0.02 per epoch", default 0 = off) multiplies by
// (1 − decay_per_epoch)^⌊s / steps_per_epoch⌋.
// s is the 0-based index of the update about to be made.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace caslayout::nn {

enum class LrShape { Constant, LinearWarmup, Cosine };

struct LrSchedule {
  LrShape shape = LrShape::Constant;
  double base_lr = 1e-4;
  int64_t warmup_steps = 0;   // LinearWarmup, Cosine
  int64_t total_steps = 0;    // Cosine: step at which min_lr is reached
  double min_lr = 0.0;        // Cosine
  double decay_per_epoch = 0.0;
  int64_t steps_per_epoch = 0;  // required when decay_per_epoch > 0
  std::vector<int64_t> restarts;  // Cosine: ends of the earlier cycles, increasing (none = one cycle)

  // InternalError naming the inconsistent field (configs validate first).
  void validate() const;
  double lr(int64_t step) const;
};

const char* lr_shape_name(LrShape s);  // "constant", "linear_warmup", "cosine"
std::optional<LrShape> lr_shape_from_name(const std::string& name);

}  // namespace caslayout::nn
