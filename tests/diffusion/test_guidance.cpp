// Gradient guidance on x0 (docs/design/samplers.md §8) with a Gaussian prior N(1, 0.5²) and a
// Gaussian likelihood y = 1.6, τ = 0.2: exact posterior N(1.5172, 0.03448).
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <vector>

#include "core/error.h"
#include "diffusion/gaussian_testbed.h"
#include "diffusion/guidance.h"

using namespace caslayout;
using namespace caslayout::diffusion;

namespace {

constexpr double kY = 1.6, kTau = 0.2;
const double kPostVar = 0.25 * kTau * kTau / (0.25 + kTau * kTau);
const double kPostMean = (kTau * kTau * 1.0 + 0.25 * kY) / (0.25 + kTau * kTau);

struct Prior {
  Schedule schedule;
  GaussianModel model{schedule, (Eigen::VectorXd(1) << 1.0).finished(),
                      (Eigen::MatrixXd(1, 1) << 0.25).finished()};
};

// L(x0) = Σ (x0 - y)²/(2τ²) over the batch.
template <typename S>
LossGradFn<S> gaussian_loss(size_t numel) {
  return [numel](const S* x0, S* grad) {
    double loss = 0;
    for (size_t i = 0; i < numel; ++i) {
      grad[i] = S((x0[i] - kY) / (kTau * kTau));
      loss += 0.5 * (x0[i] - kY) * (x0[i] - kY) / (kTau * kTau);
    }
    return loss;
  };
}

HookFactory guided(GuidanceConfig g) {
  return [g](int batch, RandomSource*) {
    auto guide =
        std::make_shared<X0Guidance<double>>(g, gaussian_loss<double>(batch), size_t(batch));
    OwnedHooks h;
    h.hooks.x0 = guide->hook();
    h.owner = guide;
    return h;
  };
}

GuidanceConfig damped() {
  GuidanceConfig g;
  g.rule = GuidanceRule::Damped;
  g.data_std = 0.5;
  g.curvature = 1 / (kTau * kTau);
  return g;
}

// DDPM from x_T ~ N(0, 1); the ODE samplers from the prior's exact marginal at n = 999 (as the
// doc).
GaussianLaw guided_law(const Prior& p, const SamplerConfig& c, const GuidanceConfig& g) {
  GaussianLaw start{Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1)};
  if (c.kind != SamplerKind::Ddpm) {
    const Level l = p.schedule.level(999);
    start.mean[0] = l.alpha * 1.0;
    start.cov(0, 0) = gaussian_marginal_var(l, 0.5);
  }
  return exact_output_law(1, start, sampler_pipeline(p.schedule, c, p.model, guided(g)));
}

}  // namespace

TEST_CASE(
    "damped x0 guidance (G3) matches the exact posterior mean for DDPM-1000, DPM++2M-25, UniPC-15",
    "[guidance]") {
  const Prior p;
  CHECK(kPostMean == Approx(1.5172).margin(1e-4));
  CHECK(kPostVar == Approx(0.03448).margin(1e-5));
  struct Row {
    const char* preset;
    double rel_var;  // docs/design/samplers.md §8 table (sampler's own floor)
  };
  for (const Row& r : {Row{"ddpm", -0.041}, Row{"dpm++2m", -0.387}, Row{"unipc", -0.619}}) {
    INFO(r.preset);
    const GaussianLaw law = guided_law(p, sampler_preset(r.preset), damped());
    CHECK(std::fabs(law.mean[0] - kPostMean) < 2e-3);
    CHECK(law.cov(0, 0) / kPostVar - 1 == Approx(r.rel_var).margin(0.006));
  }
  // λ-uniform grid ending at n = 0 (UniPC-2, N = 25): no grid floor, variance right too.
  SamplerConfig lu = sampler_preset("unipc");
  lu.num_steps = 25;
  lu.spacing = Spacing::LogSnr;
  lu.final_sigma = FinalSigma::SigmaMin;
  const GaussianLaw law = guided_law(p, lu, damped());
  CHECK(std::fabs(law.mean[0] - kPostMean) < 2e-3);
  CHECK(std::fabs(law.cov(0, 0) / kPostVar - 1) < 0.02);
}

TEST_CASE("one damped step is the Kalman update E[x0 | x_t, y]", "[guidance]") {
  const Schedule s;
  GuidanceConfig g = damped();
  X0Guidance<double> guide(g, gaussian_loss<double>(1), 1);
  for (int n : {0, 67, 500, 999}) {
    const Level l = s.level(n);
    const double prior_mean = 0.8;  // x0̂ from the model
    double x0 = prior_mean;
    guide.apply(&x0, l);
    const double P = gaussian_posterior_var(l, 0.5);
    CHECK(x0 == Approx((kTau * kTau * prior_mean + P * kY) / (kTau * kTau + P)).epsilon(1e-12));
    CHECK(guide.step_size(l) == Approx(P / (1 + P / (kTau * kTau))).epsilon(1e-12));
  }
  CHECK(guide.evaluations() == 4);
  CHECK(guide.last_loss() == Approx(0.5 * std::pow(0.8 - kY, 2) / (kTau * kTau)));
}

TEST_CASE("constant per-step guidance depends on the sampler (8, step-count table)", "[guidance]") {
  const Prior p;
  struct Row {
    double c, ddpm_mean, dpm_mean, unipc_mean;
  };
  // MC values of the doc (n = 200000, x_T ~ N(0, 1)); 5 SE ≈ 3e-3 at these spreads.
  for (const Row& r : {Row{0.10, 1.3373, 1.1502, 1.1256}, Row{0.25, 1.5269, 1.3206, 1.2807},
                       Row{0.50, 1.5927, 1.4920, 1.4550}}) {
    GuidanceConfig g;
    g.rule = GuidanceRule::Constant;
    g.weight = r.c * kTau * kTau;  // x0' = x0̂ + c (y - x0̂)
    const GaussianLaw start{Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1)};
    auto mean = [&](const char* preset) {
      return exact_output_law(
                 1, start, sampler_pipeline(p.schedule, sampler_preset(preset), p.model, guided(g)))
          .mean[0];
    };
    INFO("c = " << r.c);
    CHECK(mean("ddpm") == Approx(r.ddpm_mean).margin(3e-3));
    CHECK(mean("dpm++2m") == Approx(r.dpm_mean).margin(3e-3));
    CHECK(mean("unipc") == Approx(r.unipc_mean).margin(3e-3));
  }
}

TEST_CASE("Jacobian-free (sigma/alpha)^2 guidance diverges with few-step solvers unless capped",
          "[guidance]") {
  const Prior p;
  GuidanceConfig g2;
  g2.rule = GuidanceRule::JacobianFree;
  const GaussianLaw start{Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1)};
  auto law = [&](const char* preset, const GuidanceConfig& g) {
    return exact_output_law(
        1, start, sampler_pipeline(p.schedule, sampler_preset(preset), p.model, guided(g)));
  };
  CHECK(law("ddpm", g2).mean[0] == Approx(1.5996).margin(3e-3));  // stable with 1000 small steps
  CHECK(std::fabs(law("dpm++2m", g2).mean[0]) > 1e6);             // ≈ 1e8 in the doc
  CHECK(std::fabs(law("unipc", g2).mean[0]) > 1e9);               // ≈ 1e11
  GuidanceConfig capped = g2;
  capped.max_step = kTau * kTau;  // η κ <= 1: no overshoot past y
  const GaussianLaw c = law("dpm++2m", capped);
  CHECK(std::isfinite(c.mean[0]));
  CHECK(std::fabs(c.mean[0] - kY) < 0.1);
}

TEST_CASE("guidance: gradient clipping per sample, float path, bad configs", "[guidance]") {
  const Schedule s;
  GuidanceConfig g;
  g.rule = GuidanceRule::Constant;
  g.weight = 1.0;
  g.grad_clip_norm = 1.0;
  g.sample_size = 2;
  // Gradient = x0 itself: sample 0 has norm 5 (clipped to 1), sample 1 norm 0.5 (kept).
  LossGradFn<float> identity = [](const float* x0, float* grad) {
    for (int i = 0; i < 4; ++i) grad[i] = x0[i];
    return 0.0;
  };
  X0Guidance<float> guide(g, identity, 4);
  std::vector<float> x0 = {3.0f, 4.0f, 0.3f, 0.4f};
  guide.apply(x0.data(), s.level(10));
  CHECK(x0[0] == Approx(3.0 - 0.6));
  CHECK(x0[1] == Approx(4.0 - 0.8));
  CHECK(x0[2] == Approx(0.0).margin(1e-7));
  CHECK(x0[3] == Approx(0.0).margin(1e-7));
  GuidanceConfig bad;
  bad.data_std = 0;
  CHECK_THROWS_WITH(X0Guidance<float>(bad, identity, 4), Catch::Contains("guidance.data_std"));
  GuidanceConfig bad_size;
  bad_size.sample_size = 3;
  CHECK_THROWS_WITH(X0Guidance<float>(bad_size, identity, 4),
                    Catch::Contains("guidance.sample_size"));
}
