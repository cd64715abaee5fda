#pragma once
// Gradient guidance on the x0 prediction (docs/design/samplers.md §8), as an x0 hook of the
// samplers: x0' = x0̂ - η_t ∇_{x0} L(x0̂), applied before x0̂ enters the multistep
// history, so DPM-Solver++ and UniPC (predictor and corrector) use the guided value
// and DDPM/DDIM rebuild ε from it. One loss-gradient evaluation per model evaluation.
//
// Step rules:
//  - Damped (G3, recommended): η_t = w P_t/(1 + P_t κ), P_t = s_d² σ_t²/(α_t² s_d² + σ_t²)
//    the prior variance of x0 given x_t and κ the curvature of L (1/τ² for a Gaussian
//    likelihood of std τ). For a Gaussian prior and likelihood with w = 1 this is the
//    exact Kalman update E[x0 | x_t, y]; the step stays bounded for every sampler.
//  - JacobianFree (G2): η_t = w (σ_t/α_t)². Stable only with many small steps
//    (DDPM-1000); with few-step ODE solvers it diverges unless max_step caps η_t.
//  - Constant: η_t = w, a fixed per-step correction (the §8 step-count table: its
//    effect depends on the sampler and step count, so it does not transfer).
#include <cstddef>
#include <functional>
#include <limits>
#include <vector>

#include "diffusion/sampler.h"

namespace caslayout::diffusion {

// Writes ∇_{x0} L at x0 (whole batch, numel values) into grad and returns L (for logs).
// The relation stage passes the relation-VAE decoder's cross-entropy gradient.
template <typename S>
using LossGradFn = std::function<double(const S* x0, S* grad)>;

enum class GuidanceRule { Damped, JacobianFree, Constant };

struct GuidanceConfig {
  GuidanceRule rule = GuidanceRule::Damped;
  double weight = 1.0;     // w
  double data_std = 1.0;   // s_d: per-dimension std of the clean data (Damped)
  double curvature = 0.0;  // κ >= 0 (Damped)
  double max_step = std::numeric_limits<double>::infinity();  // cap on η_t
  // > 0: rescale each sample's gradient to at most this L2 norm (samples of sample_size values).
  double grad_clip_norm = 0.0;
  size_t sample_size = 0;  // 0 = the whole state is one sample
};

template <typename S>
class X0Guidance {
 public:
  // Throws InputError on a bad config (negative weight/std/curvature, bad sample size).
  X0Guidance(const GuidanceConfig& config, LossGradFn<S> loss_grad, size_t numel);

  // η_t at a level.
  double step_size(const Level& level) const;
  void apply(S* x0, const Level& level);
  X0Hook<S> hook() {
    return [this](S* x0, const S*, const Level& level, int) { apply(x0, level); };
  }
  double last_loss() const { return last_loss_; }
  int evaluations() const { return evaluations_; }

 private:
  GuidanceConfig config_;
  LossGradFn<S> loss_grad_;
  std::vector<S> grad_;
  double last_loss_ = 0;
  int evaluations_ = 0;
};

extern template class X0Guidance<float>;
extern template class X0Guidance<double>;

}  // namespace caslayout::diffusion
