#pragma once
// One sampler interface over a model callback: DDPM (fixed_small / fixed_large),
// DDIM (eta), DPM-Solver++ 2M/3M (data prediction) and UniPC (bh1/bh2, orders 1-3,
// predictor + corrector reusing the model output), docs/design/samplers.md §3-§6.
//
// The state is a flat array of `numel` scalars (batch x dims flattened; the caller
// owns the layout). S is float in the product and double in the tests; schedule
// coefficients are always computed in double. All buffers are allocated by the
// constructor, so `run` allocates nothing: the per-step cost is a few fused passes
// over the state.
//
// Hooks (docs/design/samplers.md §5 loop):
//  - x0 hook: called on x0̂ right after each model evaluation, before x0 clipping and
//    before it enters the multistep history (guidance, thresholding).
//  - xt hook: called at every state change with that state's level: the initial
//    state, after every update (including the final one), after every UniPC
//    corrector, after every RePaint re-noising (partial conditioning / projection).
//
// Requires: x holds x_T (e.g. standard normal draws; see docs/design/samplers.md §9.2 for exact
//   starts) on entry; rng is non-null when stochastic() (DDPM, DDIM eta > 0,
//   resampling). Ensures: x holds the sample; same inputs + same rng state => same
//   output, bit for bit.
#include <cstddef>
#include <functional>
#include <vector>

#include "diffusion/sampler_config.h"
#include "diffusion/sampler_grid.h"
#include "diffusion/sampler_random.h"
#include "diffusion/schedule.h"

namespace caslayout::diffusion {

// Model callback over the whole batch: writes its prediction (ε, x0 or v as
// SamplerConfig::prediction says) for state x_t at `level` into out[0..numel).
// level.timestep is the training index the network must be told (fractional only on
// continuous grids); the network's own time-input convention is the caller's
// concern (network_time()).
template <typename S>
using ModelFn = std::function<void(const S* x_t, const Level& level, S* out)>;

// Modifies x0̂ in place; x_t is the state the model was evaluated at.
template <typename S>
using X0Hook = std::function<void(S* x0, const S* x_t, const Level& level, int step)>;

enum class XtEvent { Initial, AfterStep, AfterCorrector, AfterRenoise };
struct XtInfo {
  const Level& level;  // the level the state is at now
  int step;            // steps completed so far (0 = initial)
  XtEvent event;
  bool is_final;  // the returned sample (after the last update)
};
template <typename S>
using XtHook = std::function<void(S* x, const XtInfo& info)>;

template <typename S>
struct SamplerHooks {
  X0Hook<S> x0;
  XtHook<S> xt;
};

template <typename S>
class Sampler {
 public:
  // Throws InputError on an invalid config (see validate()).
  Sampler(const Schedule& schedule, const SamplerConfig& config, size_t numel);
  // The history pointers refer to this object's buffers: moving keeps them valid, copying would not.
  Sampler(const Sampler&) = delete;
  Sampler& operator=(const Sampler&) = delete;
  Sampler(Sampler&&) = default;
  Sampler& operator=(Sampler&&) = default;

  void run(S* x, const ModelFn<S>& model, RandomSource* rng = nullptr,
           const SamplerHooks<S>& hooks = {});

  const SamplerConfig& config() const { return config_; }
  const SamplerGrid& grid() const { return grid_; }
  size_t numel() const { return numel_; }
  bool stochastic() const;
  int evaluations_per_run() const;

 private:
  void run_single_step(S* x, const ModelFn<S>& model, RandomSource* rng,
                       const SamplerHooks<S>& hooks);
  void run_dpm(S* x, const ModelFn<S>& model, const SamplerHooks<S>& hooks);
  void run_unipc(S* x, const ModelFn<S>& model, const SamplerHooks<S>& hooks);
  // Model output -> x0̂ in m (and ε in eps when non-null), then the x0 hook and clipping.
  void evaluate(const S* x, const ModelFn<S>& model, const Level& level, int step, S* m, S* eps,
                const SamplerHooks<S>& hooks);
  void project(S* x, const SamplerHooks<S>& hooks, const Level& level, int step, XtEvent event,
               bool is_final);
  // Multistep history, newest first: hist_[0] = m at the current grid point.
  S* push_history();
  S* spare_history() { return spare_; }

  SamplerConfig config_;
  SamplerGrid grid_;
  size_t numel_;
  std::vector<S> out_, eps_, noise_, last_x_;
  std::vector<std::vector<S>> history_storage_;
  std::vector<S*> hist_;  // size = config order (multistep) or 1
  int hist_count_ = 0;
  S* spare_ = nullptr;
};

extern template class Sampler<float>;
extern template class Sampler<double>;

}  // namespace caslayout::diffusion
