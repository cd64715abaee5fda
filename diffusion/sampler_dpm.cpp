// DPM-Solver++ multistep (data prediction), orders 1-3 (docs/design/samplers.md §5), with
// diffusers' order bookkeeping reproduced exactly.
#include <cmath>

#include "core/error.h"
#include "diffusion/sampler.h"
#include "diffusion/sampler_kernels.h"

namespace caslayout::diffusion {

template <typename S>
void Sampler<S>::run_dpm(S* x, const ModelFn<S>& model, const SamplerHooks<S>& hooks) {
  const size_t n = numel_;
  const int num_steps = grid_.num_steps();
  const int solver_order = config_.order;
  int lower_order_nums = 0;
  for (int i = 0; i < num_steps; ++i) {
    const Level& s0 = grid_.from[i];
    const Level& t = grid_.to[i];
    evaluate(x, model, s0, i, spare_history(), nullptr, hooks);
    push_history();
    const bool last = i == num_steps - 1 &&
                      (config_.euler_at_final || (config_.lower_order_final && num_steps < 15) ||
                       config_.final_sigma == FinalSigma::Zero);
    const bool second_last = i == num_steps - 2 && config_.lower_order_final && num_steps < 15;
    int order;
    if (solver_order == 1 || lower_order_nums < 1 || last)
      order = 1;
    else if (solver_order == 2 || lower_order_nums < 2 || second_last)
      order = 2;
    else
      order = 3;

    if (t.clean()) {
      // σ_t = 0: every order collapses to x_t = x0̂ (h = ∞; never evaluate log 0).
      std::copy(hist_[0], hist_[0] + n, x);
    } else {
      const double h = t.lambda - s0.lambda;
      const double phi = std::expm1(-h);  // e^{-h} - 1 < 0
      const double ratio = t.sigma / s0.sigma;
      const double at = t.alpha;
      // x_t = ratio x - α_t φ m0 + (higher-order terms as combinations of m0, m1, m2)
      double c[3] = {-at * phi, 0, 0};
      if (order == 2) {
        const double r0 = (s0.lambda - grid_.from[i - 1].lambda) / h;
        // D1 = (m0 - m1)/r0
        const double w = config_.dpm_solver_type == DpmSolverType::Midpoint ? -0.5 * at * phi
                                                                            : at * (phi / h + 1);
        c[0] += w / r0;
        c[1] -= w / r0;
      } else if (order == 3) {
        const double r0 = (s0.lambda - grid_.from[i - 1].lambda) / h;
        const double r1 = (grid_.from[i - 1].lambda - grid_.from[i - 2].lambda) / h;
        // Da = (m0-m1)/r0, Db = (m1-m2)/r1, D1 = Da + r0/(r0+r1)(Da-Db), D2 = (Da-Db)/(r0+r1)
        const double da[3] = {1 / r0, -1 / r0, 0}, db[3] = {0, 1 / r1, -1 / r1};
        const double d2_scale = config_.dpm3m_exact_d2 ? 2.0 : 1.0;
        const double w1 = at * (phi / h + 1);
        const double w2 = -at * ((phi + h) / (h * h) - 0.5);
        for (int k = 0; k < 3; ++k) {
          const double d1 = da[k] + r0 / (r0 + r1) * (da[k] - db[k]);
          const double d2 = d2_scale * (da[k] - db[k]) / (r0 + r1);
          c[k] += w1 * d1 + w2 * d2;
        }
      }
      kernels::Combination<S> update;
      update.add(ratio, x);
      for (int k = 0; k < order; ++k) update.add(c[k], hist_[k]);
      update.write(x, n);
    }
    project(x, hooks, t, i + 1, XtEvent::AfterStep, i == num_steps - 1);
    if (lower_order_nums < solver_order) ++lower_order_nums;
  }
}

template void Sampler<float>::run_dpm(float*, const ModelFn<float>&, const SamplerHooks<float>&);
template void Sampler<double>::run_dpm(double*, const ModelFn<double>&,
                                       const SamplerHooks<double>&);

}  // namespace caslayout::diffusion
