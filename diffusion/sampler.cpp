#include "diffusion/sampler.h"

#include <algorithm>

#include "core/error.h"
#include "diffusion/sampler_kernels.h"

namespace caslayout::diffusion {

namespace {

// ε = (x - α x0̂)/σ, the noise a clean estimate implies at level (α, σ).
template <typename S>
void eps_from_x0(const S* x, const S* x0, double a, double s, size_t n, S* eps) {
  const S cx = S(1 / s), cm = S(-a / s);
  for (size_t i = 0; i < n; ++i) eps[i] = cx * x[i] + cm * x0[i];
}

}  // namespace

template <typename S>
Sampler<S>::Sampler(const Schedule& schedule, const SamplerConfig& config, size_t numel)
    : config_(config), grid_(build_grid(schedule, config)), numel_(numel) {
  CL_CHECK(numel > 0, "empty sampler state");
  const bool multistep =
      config.kind == SamplerKind::DpmSolverPP || config.kind == SamplerKind::UniPC;
  out_.assign(numel, S(0));
  // Multistep: `order` stored outputs plus one for the newest (the UniPC corrector
  // needs the new output beside the full history before it is pushed).
  const int buffers = multistep ? config.order + 1 : 1;
  history_storage_.assign(buffers, std::vector<S>(numel, S(0)));
  hist_.assign(multistep ? config.order : 1, nullptr);
  if (config.kind == SamplerKind::Ddim) eps_.assign(numel, S(0));
  if (stochastic()) noise_.assign(numel, S(0));
  if (config.kind == SamplerKind::UniPC && config.corrector) last_x_.assign(numel, S(0));
}

template <typename S>
bool Sampler<S>::stochastic() const {
  if (config_.resample_count > 1) return true;
  if (config_.kind == SamplerKind::Ddpm) return true;
  return config_.kind == SamplerKind::Ddim && config_.eta > 0;
}

template <typename S>
int Sampler<S>::evaluations_per_run() const {
  const int n = grid_.num_steps();
  if (config_.resample_count <= 1) return n;
  // RePaint: every step but the last is taken resample_count times.
  return (n - 1) * config_.resample_count + 1;
}

template <typename S>
void Sampler<S>::run(S* x, const ModelFn<S>& model, RandomSource* rng,
                     const SamplerHooks<S>& hooks) {
  CL_CHECK(x != nullptr && model, "sampler run without state or model");
  CL_CHECK(!stochastic() || rng != nullptr, describe(config_), " needs a random source");
  hist_count_ = 0;
  std::fill(hist_.begin(), hist_.end(), nullptr);
  spare_ = history_storage_[0].data();
  project(x, hooks, grid_.from[0], 0, XtEvent::Initial, false);
  switch (config_.kind) {
    case SamplerKind::Ddpm:
    case SamplerKind::Ddim:
      run_single_step(x, model, rng, hooks);
      break;
    case SamplerKind::DpmSolverPP:
      run_dpm(x, model, hooks);
      break;
    case SamplerKind::UniPC:
      run_unipc(x, model, hooks);
      break;
  }
}

template <typename S>
void Sampler<S>::evaluate(const S* x, const ModelFn<S>& model, const Level& level, int step, S* m,
                          S* eps, const SamplerHooks<S>& hooks) {
  CL_CHECK(!level.clean(), "model evaluated at the clean level");
  model(x, level, out_.data());
  const size_t n = numel_;
  const double a = level.alpha, s = level.sigma;
  const S* o = out_.data();
  switch (config_.prediction) {
    case PredictionType::Epsilon: {
      // x0̂ = (x - σ ε)/α
      const S cx = S(1 / a), co = S(-s / a);
      for (size_t i = 0; i < n; ++i) m[i] = cx * x[i] + co * o[i];
      if (eps) std::copy(o, o + n, eps);
      break;
    }
    case PredictionType::X0: {
      std::copy(o, o + n, m);
      if (eps) eps_from_x0(x, o, a, s, n, eps);
      break;
    }
    case PredictionType::V: {
      const S sa = S(a), ss = S(s);  // x0 = α x - σ v, ε = σ x + α v
      for (size_t i = 0; i < n; ++i) m[i] = sa * x[i] - ss * o[i];
      if (eps)
        for (size_t i = 0; i < n; ++i) eps[i] = ss * x[i] + sa * o[i];
      break;
    }
  }
  if (hooks.x0) {
    hooks.x0(m, x, level, step);
    // Guidance changed x0̂: the ε the update uses must follow (docs/design/samplers.md §8).
    if (eps) eps_from_x0(x, m, a, s, n, eps);
  }
  if (config_.clip_x0) {
    kernels::clip(m, n, config_.clip_range);
    if (eps && config_.use_clipped_model_output) eps_from_x0(x, m, a, s, n, eps);
  }
}

template <typename S>
void Sampler<S>::project(S* x, const SamplerHooks<S>& hooks, const Level& level, int step,
                         XtEvent event, bool is_final) {
  if (hooks.xt) hooks.xt(x, XtInfo{level, step, event, is_final});
}

template <typename S>
S* Sampler<S>::push_history() {
  S* newest = spare_;
  const int cap = int(hist_.size());
  S* dropped = hist_count_ == cap ? hist_[cap - 1] : nullptr;
  for (int k = std::min(hist_count_, cap - 1); k > 0; --k) hist_[k] = hist_[k - 1];
  hist_[0] = newest;
  if (hist_count_ < cap) {
    ++hist_count_;
    // Buffers are handed out in order until the history is full.
    spare_ = history_storage_[hist_count_].data();
  } else {
    spare_ = dropped;
  }
  return newest;
}

template class Sampler<float>;
template class Sampler<double>;

}  // namespace caslayout::diffusion
