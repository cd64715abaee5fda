#include "diffusion/objective.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace caslayout::diffusion {

int draw_training_index(const ObjectiveConfig& config, int num_train, RandomSource& rng) {
  const int n = num_train - config.t_min;
  if (config.t_power == 1.0) return config.t_min + int(rng.uniform_index(uint64_t(n)));
  constexpr uint64_t kGrid = uint64_t(1) << 30;  // u on a grid far finer than the T levels
  const double u = (double(rng.uniform_index(kGrid)) + 0.5) / double(kGrid);
  return config.t_min + std::min(n - 1, int(double(n) * std::pow(u, config.t_power)));
}

ObjectiveConfig fixed_time_objective(ObjectiveConfig config) {
  config.t_min = 0;
  config.t_power = 1.0;
  return config;
}

template <typename S>
void make_training_batch(const Schedule& schedule, const ObjectiveConfig& config, const S* x0,
                         size_t batch, size_t sample_size, const ObjectiveMasks& masks,
                         RandomSource& rng, ObjectiveBatch<S>* out) {
  const int num_train = schedule.num_train_steps();
  if (config.t_min < 0 || config.t_min >= num_train)
    throw InputError(
        SourceLoc{"", 0, 0, "objective.t_min"},
        "expected in [0, " + std::to_string(num_train) + "), got " + std::to_string(config.t_min));
  CL_CHECK(out != nullptr && x0 != nullptr && batch > 0 && sample_size > 0, "empty training batch");
  const size_t numel = batch * sample_size;
  for (const auto* m : {&masks.noised, &masks.valid, &masks.kept})
    CL_CHECK(m->empty() || m->size() == numel, "mask of ", m->size(), " values for ", numel);

  if (!(config.t_power >= 1.0 && config.t_power <= 100.0))
    throw InputError(SourceLoc{"", 0, 0, "objective.t_power"},
                     "expected a power in [1, 100], got " + std::to_string(config.t_power));
  out->t.resize(batch);
  for (size_t b = 0; b < batch; ++b) out->t[b] = draw_training_index(config, num_train, rng);
  out->noise.resize(numel);
  rng.fill_normal(out->noise.data(), numel);
  out->x_t.resize(numel);
  out->target.resize(numel);
  out->weight.resize(numel);
  out->weighted_count = 0;
  for (size_t b = 0; b < batch; ++b) {
    const Level level = schedule.level(out->t[b]);
    const S a = S(level.alpha), s = S(level.sigma);
    for (size_t j = b * sample_size; j < (b + 1) * sample_size; ++j) {
      const bool noised = masks.noised.empty() || masks.noised[j];
      const bool valid = masks.valid.empty() || masks.valid[j];
      const bool kept = !masks.kept.empty() && masks.kept[j];
      if (noised && valid && !kept) {
        out->x_t[j] = a * x0[j] + s * out->noise[j];
        out->target[j] = objective_target(config.prediction, level, x0[j], out->noise[j]);
        out->weight[j] = S(1);
        ++out->weighted_count;
      } else {
        // Held clean: given fields, zero placeholders, padding and completion-kept entries.
        out->noise[j] = S(0);
        out->x_t[j] = x0[j];
        out->target[j] = S(0);
        out->weight[j] = S(0);
      }
    }
  }
}

template void make_training_batch<float>(const Schedule&, const ObjectiveConfig&, const float*,
                                         size_t, size_t, const ObjectiveMasks&, RandomSource&,
                                         ObjectiveBatch<float>*);
template void make_training_batch<double>(const Schedule&, const ObjectiveConfig&, const double*,
                                          size_t, size_t, const ObjectiveMasks&, RandomSource&,
                                          ObjectiveBatch<double>*);

}  // namespace caslayout::diffusion
