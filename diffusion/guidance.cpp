#include "diffusion/guidance.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace caslayout::diffusion {

namespace {
InputError guidance_error(const std::string& field, const std::string& what) {
  return InputError(SourceLoc{"", 0, 0, "guidance." + field}, what);
}
}  // namespace

template <typename S>
X0Guidance<S>::X0Guidance(const GuidanceConfig& config, LossGradFn<S> loss_grad, size_t numel)
    : config_(config), loss_grad_(std::move(loss_grad)), grad_(numel, S(0)) {
  CL_CHECK(loss_grad_ && numel > 0, "guidance without a loss gradient or state");
  if (!(config.weight >= 0))
    throw guidance_error("weight", "expected >= 0, got " + std::to_string(config.weight));
  if (!(config.data_std > 0))
    throw guidance_error("data_std", "expected > 0, got " + std::to_string(config.data_std));
  if (!(config.curvature >= 0))
    throw guidance_error("curvature", "expected >= 0, got " + std::to_string(config.curvature));
  if (!(config.max_step > 0))
    throw guidance_error("max_step", "expected > 0, got " + std::to_string(config.max_step));
  if (!(config.grad_clip_norm >= 0))
    throw guidance_error("grad_clip_norm",
                         "expected >= 0, got " + std::to_string(config.grad_clip_norm));
  if (config.sample_size != 0 && numel % config.sample_size != 0)
    throw guidance_error("sample_size", "state of " + std::to_string(numel) +
                                            " values is not a multiple of " +
                                            std::to_string(config.sample_size));
}

template <typename S>
double X0Guidance<S>::step_size(const Level& level) const {
  double eta;
  const double a2 = level.alpha * level.alpha, s2 = level.sigma * level.sigma;
  if (config_.rule == GuidanceRule::Damped) {
    const double sd2 = config_.data_std * config_.data_std;
    const double p = sd2 * s2 / (a2 * sd2 + s2);  // P_t = Var(x0 | x_t) under the prior
    eta = config_.weight * p / (1 + p * config_.curvature);
  } else if (config_.rule == GuidanceRule::JacobianFree) {
    eta = config_.weight * s2 / a2;  // J ≈ I/α: ε-space scaling (σ/α)²
  } else {
    eta = config_.weight;
  }
  return std::min(eta, config_.max_step);
}

template <typename S>
void X0Guidance<S>::apply(S* x0, const Level& level) {
  const size_t n = grad_.size();
  last_loss_ = loss_grad_(x0, grad_.data());
  ++evaluations_;
  if (config_.grad_clip_norm > 0) {
    const size_t chunk = config_.sample_size ? config_.sample_size : n;
    for (size_t b = 0; b < n; b += chunk) {
      double sq = 0;
      for (size_t i = b; i < b + chunk; ++i) sq += double(grad_[i]) * double(grad_[i]);
      const double norm = std::sqrt(sq);
      if (norm > config_.grad_clip_norm) {
        const S scale = S(config_.grad_clip_norm / norm);
        for (size_t i = b; i < b + chunk; ++i) grad_[i] *= scale;
      }
    }
  }
  const S eta = S(step_size(level));
  for (size_t i = 0; i < n; ++i) x0[i] -= eta * grad_[i];
}

template class X0Guidance<float>;
template class X0Guidance<double>;

}  // namespace caslayout::diffusion
