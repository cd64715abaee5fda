#include "nn/lr_schedule.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace caslayout::nn {

void LrSchedule::validate() const {
  CL_CHECK(base_lr >= 0 && min_lr >= 0, "LrSchedule: negative learning rate (base ", base_lr, ", min ", min_lr, ")");
  CL_CHECK(warmup_steps >= 0, "LrSchedule: negative warmup_steps ", warmup_steps);
  CL_CHECK(shape != LrShape::Constant || warmup_steps == 0,
           "LrSchedule: a constant schedule has no warm-up (use linear_warmup)");
  CL_CHECK(shape != LrShape::LinearWarmup || warmup_steps > 0, "LrSchedule: linear_warmup needs warmup_steps > 0");
  CL_CHECK(shape != LrShape::Cosine || total_steps > warmup_steps, "LrSchedule: cosine needs total_steps (",
           total_steps, ") > warmup_steps (", warmup_steps, ")");
  int64_t prev = warmup_steps;
  for (int64_t r : restarts) {
    CL_CHECK(shape == LrShape::Cosine && r > prev && r < total_steps, "LrSchedule: restart ", r,
             " needs a cosine schedule and warmup_steps (", warmup_steps,
             ") < restarts, increasing, < total_steps (", total_steps, ")");
    prev = r;
  }
  CL_CHECK(decay_per_epoch >= 0 && decay_per_epoch < 1, "LrSchedule: decay_per_epoch ", decay_per_epoch,
           " outside [0, 1)");
  CL_CHECK(decay_per_epoch == 0 || steps_per_epoch > 0, "LrSchedule: decay_per_epoch needs steps_per_epoch > 0");
}

double LrSchedule::lr(int64_t step) const {
  CL_CHECK(step >= 0, "LrSchedule: negative step ", step);
  double v = base_lr;
  if (shape != LrShape::Constant && step < warmup_steps) {
    v = base_lr * static_cast<double>(step + 1) / static_cast<double>(warmup_steps);
  } else if (shape == LrShape::Cosine) {
    int64_t total = total_steps;
    for (int64_t r : restarts)
      if (step < r) {
        total = r;
        break;
      }
    const double u = std::clamp(static_cast<double>(step - warmup_steps) /
                                    static_cast<double>(total - warmup_steps),
                                0.0, 1.0);
    v = min_lr + (base_lr - min_lr) * 0.5 * (1.0 + std::cos(M_PI * u));
  }
  if (decay_per_epoch > 0)
    v *= std::pow(1.0 - decay_per_epoch, static_cast<double>(step / steps_per_epoch));
  return v;
}

const char* lr_shape_name(LrShape s) {
  switch (s) {
    case LrShape::Constant: return "constant";
    case LrShape::LinearWarmup: return "linear_warmup";
    case LrShape::Cosine: return "cosine";
  }
  return "?";
}

std::optional<LrShape> lr_shape_from_name(const std::string& name) {
  for (LrShape s : {LrShape::Constant, LrShape::LinearWarmup, LrShape::Cosine})
    if (name == lr_shape_name(s)) return s;
  return std::nullopt;
}

}  // namespace caslayout::nn
