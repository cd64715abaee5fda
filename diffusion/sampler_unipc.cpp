// UniPC multistep, data prediction, B(h) variants bh1/bh2, orders 1-3
// (docs/design/samplers.md §6): predictor UniP-p, corrector UniC-p reusing the model output at
// the uncorrected point, the 0.5 shortcuts kept for parity with diffusers, σ = 0
// special-cased for both variants (§6.6).
#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "diffusion/sampler.h"
#include "diffusion/sampler_kernels.h"

namespace caslayout::diffusion {

namespace {

// Coefficients of one UniPC interval s0 -> t of order p: x_new = ratio * x + Σ_k cm[k] * m_k,
// where m_0 is the output at s0, m_j (j = 1..p-1) those at the previous points with
// lambdas prev_lambda[j-1], and, for the corrector, cm[p] weighs the new output m_t.
struct UniCoefficients {
  double ratio;
  double cm[4];
};

UniCoefficients unipc_coefficients(const Level& s0, const Level& t, const double* prev_lambda,
                                   int p, bool corrector, UniPcVariant variant) {
  const double h = t.lambda - s0.lambda;
  const double hh = -h;  // data prediction
  const double hphi1 = std::expm1(hh);
  const double B = variant == UniPcVariant::Bh1 ? hh : std::expm1(hh);
  // b_k = k! g_k / B with g_1 = hphi1/hh - 1, g_{k+1} = g_k/hh - 1/(k+1)!
  double b[3];
  double g = hphi1 / hh - 1, factorial = 1;
  for (int k = 1; k <= p; ++k) {
    b[k - 1] = g * factorial / B;
    factorial *= k + 1;
    g = g / hh - 1 / factorial;
  }
  double r[3];  // r_1..r_{p-1}, then 1 for the new point
  for (int j = 1; j < p; ++j) r[j - 1] = (prev_lambda[j - 1] - s0.lambda) / h;
  r[p - 1] = 1;

  double rho[3] = {0, 0, 0};
  const int unknowns = corrector ? p : p - 1;
  if (!corrector && p == 2) {
    rho[0] = 0.5;  // predictor shortcut (original code and diffusers)
  } else if (corrector && p == 1) {
    rho[0] = 0.5;  // corrector shortcut
  } else if (unknowns > 0) {
    // Vandermonde R[k][j] = r_j^k, k, j < unknowns.
    double a[3][3], rhs[3];
    for (int k = 0; k < unknowns; ++k) {
      for (int j = 0; j < unknowns; ++j) a[k][j] = std::pow(r[j], k);
      rhs[k] = b[k];
    }
    kernels::solve_small(unknowns, a, rhs, rho);
  }

  UniCoefficients c;
  c.ratio = t.sigma / s0.sigma;
  const double at = t.alpha;
  for (double& v : c.cm) v = 0;
  c.cm[0] = -at * hphi1;
  // - α_t B Σ_j ρ_j D_j with D_j = (m_j - m0)/r_j
  for (int j = 1; j < p; ++j) {
    const double w = -at * B * rho[j - 1] / r[j - 1];
    c.cm[j] += w;
    c.cm[0] -= w;
  }
  if (corrector) {
    // - α_t B ρ_p (m_t - m0)
    const double w = -at * B * rho[p - 1];
    c.cm[p] += w;
    c.cm[0] -= w;
  }
  return c;
}

}  // namespace

template <typename S>
void Sampler<S>::run_unipc(S* x, const ModelFn<S>& model, const SamplerHooks<S>& hooks) {
  const size_t n = numel_;
  const int num_steps = grid_.num_steps();
  const int solver_order = config_.order;
  int lower_order_nums = 0;
  int prev_order = 0;
  bool have_last = false;
  // With the corrector the state ping-pongs between x and last_x_: the predictor
  // writes into the other buffer, so the pre-predictor state the next corrector
  // starts from is kept without a copy.
  S* cur = x;
  S* last = config_.corrector ? last_x_.data() : nullptr;
  for (int i = 0; i < num_steps; ++i) {
    const Level& s = grid_.from[i];
    S* m_new = spare_history();
    evaluate(cur, model, s, i, m_new, nullptr, hooks);  // the one NFE of this step

    const bool skip = std::find(config_.disable_corrector.begin(), config_.disable_corrector.end(),
                                i - 1) != config_.disable_corrector.end();
    if (i > 0 && config_.corrector && have_last && !skip) {
      // UniC-p on the interval from[i-1] -> from[i], from the pre-predictor state, with m_new as
      // m_t.
      double prev_lambda[2];
      for (int j = 1; j < prev_order; ++j) prev_lambda[j - 1] = grid_.from[i - 1 - j].lambda;
      const UniCoefficients c = unipc_coefficients(grid_.from[i - 1], s, prev_lambda, prev_order,
                                                   true, config_.unipc_variant);
      kernels::Combination<S> corr;
      corr.add(c.ratio, last);
      for (int k = 0; k < prev_order; ++k) corr.add(c.cm[k], hist_[k]);
      corr.add(c.cm[prev_order], m_new);
      corr.write(cur, n);
      project(cur, hooks, s, i, XtEvent::AfterCorrector, false);
    }
    push_history();

    int order = config_.lower_order_final ? std::min(solver_order, num_steps - i) : solver_order;
    order = std::min(order, lower_order_nums + 1);  // warm-up
    prev_order = order;
    S* dst = config_.corrector ? last : cur;
    const Level& t = grid_.to[i];
    if (t.clean()) {
      std::copy(hist_[0], hist_[0] + n, dst);  // σ_t = 0: the limit of both variants (§6.6)
    } else {
      double prev_lambda[2];
      for (int j = 1; j < order; ++j) prev_lambda[j - 1] = grid_.from[i - j].lambda;
      const UniCoefficients c =
          unipc_coefficients(s, t, prev_lambda, order, false, config_.unipc_variant);
      kernels::Combination<S> pred;
      pred.add(c.ratio, cur);
      for (int k = 0; k < order; ++k) pred.add(c.cm[k], hist_[k]);
      pred.write(dst, n);
    }
    if (config_.corrector) {
      std::swap(cur, last);  // cur = x_pred, last = the state it was predicted from
      have_last = true;
    }
    project(cur, hooks, t, i + 1, XtEvent::AfterStep, i == num_steps - 1);
    if (lower_order_nums < solver_order) ++lower_order_nums;
  }
  if (cur != x) std::copy(cur, cur + n, x);
}

template void Sampler<float>::run_unipc(float*, const ModelFn<float>&, const SamplerHooks<float>&);
template void Sampler<double>::run_unipc(double*, const ModelFn<double>&,
                                         const SamplerHooks<double>&);

}  // namespace caslayout::diffusion
