// DDPM ancestral sampling and DDIM (docs/design/samplers.md §3, §4.1), with optional RePaint
// resampling (§7 b): one model evaluation per step, no history.
#include <cmath>

#include "core/error.h"
#include "diffusion/sampler.h"
#include "diffusion/sampler_kernels.h"

namespace caslayout::diffusion {

template <typename S>
void Sampler<S>::run_single_step(S* x, const ModelFn<S>& model, RandomSource* rng,
                                 const SamplerHooks<S>& hooks) {
  const size_t n = numel_;
  const int steps = grid_.num_steps();
  const bool ddim = config_.kind == SamplerKind::Ddim;
  S* m = history_storage_[0].data();
  S* eps = ddim ? eps_.data() : nullptr;
  int evaluation = 0;
  for (int i = 0; i < steps; ++i) {
    const Level& from = grid_.from[i];
    const Level& to = grid_.to[i];
    const bool last = i + 1 == steps;
    const int passes = last ? 1 : config_.resample_count;
    const Posterior post = ddpm_posterior(from, to);
    for (int pass = 0; pass < passes; ++pass) {
      evaluate(x, model, from, evaluation++, m, eps, hooks);
      kernels::Combination<S> update;
      if (!ddim) {
        // μ = c0 x0̂ + ct x; noise only when the current timestep is > 0 (diffusers rule).
        update.add(post.ct, x).add(post.c0, m);
        const double var =
            config_.variance == DdpmVariance::FixedSmall ? post.posterior_var : post.beta;
        if (from.timestep > 0) {
          rng->fill_normal(noise_.data(), n);
          update.add(std::sqrt(var), noise_.data());
        }
      } else {
        // x_p = α_p x0̂ + sqrt(σ_p² - s²) ε̂ + s z,  s = η σ_p/σ_t sqrt(1 - ᾱ_t/ᾱ_p)
        const double s = config_.eta * to.sigma / from.sigma * std::sqrt(post.beta);
        const double dir = std::sqrt(std::max(to.sigma * to.sigma - s * s, 0.0));
        update.add(to.alpha, m).add(dir, eps);
        if (s > 0) {
          rng->fill_normal(noise_.data(), n);
          update.add(s, noise_.data());
        }
      }
      update.write(x, n);
      project(x, hooks, to, i + 1, XtEvent::AfterStep, last);
      if (pass + 1 < passes) {
        // RePaint: back to the step's start level, x_t = sqrt(ᾱ_t/ᾱ_p) x_p + sqrt(1 - ᾱ_t/ᾱ_p) z.
        rng->fill_normal(noise_.data(), n);
        kernels::Combination<S> renoise;
        renoise.add(std::exp(0.5 * (from.log_alpha_bar - to.log_alpha_bar)), x)
            .add(std::sqrt(post.beta), noise_.data());
        renoise.write(x, n);
        project(x, hooks, from, i, XtEvent::AfterRenoise, false);
      }
    }
  }
}

template void Sampler<float>::run_single_step(float*, const ModelFn<float>&, RandomSource*,
                                              const SamplerHooks<float>&);
template void Sampler<double>::run_single_step(double*, const ModelFn<double>&, RandomSource*,
                                               const SamplerHooks<double>&);

}  // namespace caslayout::diffusion
