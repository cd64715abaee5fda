// Partial conditioning on the correlated 2-D Gaussian of docs/design/samplers.md §7:
// μ = (1, -0.5), s = (0.5, 0.5), ρ = 0.8, known x[0] = y = 1.6; the exact conditional
// of x[1] is N(-0.02, 0.09). Moments are exact (probe propagation), so the doc's
// Monte-Carlo values (n = 200000: SE mean 7e-4, var 3e-4) are met within 5 SE.
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <vector>

#include "diffusion/conditioning.h"
#include "diffusion/gaussian_testbed.h"

using namespace caslayout;
using namespace caslayout::diffusion;

namespace {

constexpr double kY = 1.6, kCondMean = -0.02, kCondVar = 0.09;
constexpr double kSeMean = 7e-4, kSeVar = 3e-4;

struct TwoD {
  Schedule schedule;
  Eigen::VectorXd mu = Eigen::Vector2d(1.0, -0.5);
  Eigen::MatrixXd cov = (Eigen::Matrix2d() << 0.25, 0.2, 0.2, 0.25).finished();
  GaussianModel conditional{schedule,     mu, cov, PredictionType::Epsilon, GaussianTime::Level,
                            {true, false}};
  GaussianModel unconditional{schedule, mu, cov};
};

HookFactory conditioning(ConditioningMode mode, ReplaceNoise noise) {
  return [mode, noise](int batch, RandomSource* rng) {
    std::vector<uint8_t> mask(2 * batch, 0);
    std::vector<double> values(2 * batch, 0.0);
    for (int b = 0; b < batch; ++b) mask[2 * b] = 1, values[2 * b] = kY;
    auto pc = std::make_shared<PartialConditioning<double>>(mode, mask, values, noise, rng);
    OwnedHooks h;
    h.hooks.xt = pc->hook();
    h.owner = pc;
    return h;
  };
}

GaussianLaw law_of(const TwoD& g, const SamplerConfig& c, const GaussianModel& model,
                   ConditioningMode mode, ReplaceNoise noise = ReplaceNoise::Fixed) {
  const GaussianLaw start{Eigen::VectorXd::Zero(2), Eigen::MatrixXd::Identity(2, 2)};
  return exact_output_law(2, start,
                          sampler_pipeline(g.schedule, c, model, conditioning(mode, noise)));
}

void check_row(const GaussianLaw& law, double mean, double var) {
  INFO("mean(x1) " << law.mean[1] << " (doc " << mean << "), var(x1) " << law.cov(1, 1) << " (doc "
                   << var << ")");
  CHECK(law.mean[0] == Approx(kY).margin(1e-12));  // the known coordinate is returned exactly
  CHECK(law.cov(0, 0) == Approx(0).margin(1e-20));
  CHECK(std::fabs(law.mean[1] - mean) < 5 * kSeMean);
  CHECK(std::fabs(law.cov(1, 1) - var) < 5 * kSeVar + 0.002 * var);
}

}  // namespace

TEST_CASE("(a) held clean + exact conditional model: every sampler samples the conditional",
          "[conditioning]") {
  const TwoD g;
  // The 1-D problem the held-clean run must reduce to: N(-0.02, 0.3²) on its own.
  Eigen::VectorXd mc(1);
  mc << kCondMean;
  Eigen::MatrixXd vc(1, 1);
  vc << kCondVar;
  const GaussianModel one_d(g.schedule, mc, vc);
  const GaussianLaw start1{Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1)};
  struct Row {
    const char* preset;
    double mean, var, rel_err;
  };
  const Row rows[] = {{"ddpm", -0.0206, 0.0875, -0.028},  {"dpm++2m", -0.0203, 0.0740, -0.178},
                      {"unipc", -0.0196, 0.0556, -0.382}, {"dpm++3m", -0.0200, 0.0, 0.0},
                      {"ddim", -0.0200, 0.0, 0.0},        {"unipc-3-bh1", -0.0200, 0.0, 0.0}};
  for (const Row& r : rows) {
    INFO(r.preset);
    const SamplerConfig c = sampler_preset(r.preset);
    const GaussianLaw law = law_of(g, c, g.conditional, ConditioningMode::HeldClean);
    const GaussianLaw ref = exact_output_law(1, start1, sampler_pipeline(g.schedule, c, one_d));
    // Identical to the sampler's own behaviour on the conditional law...
    CHECK(law.mean[1] == Approx(ref.mean[0]).margin(1e-12));
    CHECK(law.cov(1, 1) == Approx(ref.cov(0, 0)).margin(1e-12));
    CHECK(law.mean[0] == Approx(kY).margin(1e-12));
    // ...whose mean is the conditional mean (start mismatch only) and whose variance
    // error is the sampler's normal discretisation / grid-floor error of docs/design/samplers.md §7.
    CHECK(std::fabs(law.mean[1] - kCondMean) < 5 * kSeMean);
    if (r.var > 0) {
      check_row(law, r.mean, r.var);
      CHECK(law.cov(1, 1) / kCondVar - 1 == Approx(r.rel_err).margin(0.006));
    }
  }
}

TEST_CASE("(b) RePaint replacement is biased for correlated dims; resampling reduces the bias",
          "[conditioning]") {
  const TwoD g;
  using CM = ConditioningMode;
  using RN = ReplaceNoise;
  SamplerConfig ddpm = sampler_preset("ddpm"), dpm = sampler_preset("dpm++2m"),
                uni = sampler_preset("unipc");
  const GaussianLaw fresh = law_of(g, ddpm, g.unconditional, CM::Replace, RN::Fresh);
  check_row(fresh, -0.2014, 0.1224);
  check_row(law_of(g, ddpm, g.unconditional, CM::Replace, RN::Fixed), -0.2007, 0.1437);
  check_row(law_of(g, dpm, g.unconditional, CM::Replace, RN::Fixed), -0.2637, 0.1451);
  check_row(law_of(g, dpm, g.unconditional, CM::Replace, RN::Fresh), -0.2638, 0.1298);
  check_row(law_of(g, uni, g.unconditional, CM::Replace, RN::Fixed), -0.2654, 0.1323);
  check_row(law_of(g, uni, g.unconditional, CM::Replace, RN::Fresh), -0.2656, 0.1183);
  // (c) known entries kept clean but fed to an unconditional model: also biased.
  check_row(law_of(g, ddpm, g.unconditional, CM::HeldClean), -0.1491, 0.1213);
  check_row(law_of(g, dpm, g.unconditional, CM::HeldClean), -0.2061, 0.1269);
  // RePaint resampling, U = 10 on DDPM-250: the bias drops from -0.18 to -0.02.
  SamplerConfig repaint = sampler_preset("ddpm");
  repaint.num_steps = 250;
  repaint.resample_count = 10;
  const GaussianLaw resampled = law_of(g, repaint, g.unconditional, CM::Replace, RN::Fresh);
  check_row(resampled, -0.0414, 0.0738);
  CHECK(std::fabs(resampled.mean[1] - kCondMean) < 0.2 * std::fabs(fresh.mean[1] - kCondMean));
  // With ρ = 0 replacement is unbiased: the marginal of x1.
  TwoD indep;
  indep.cov(0, 1) = indep.cov(1, 0) = 0;
  const GaussianModel unc(indep.schedule, indep.mu, indep.cov);
  CHECK(law_of(indep, dpm, unc, CM::Replace, RN::Fixed).mean[1] == Approx(-0.5).margin(5e-3));
}

TEST_CASE(
    "known values are what the model sees at every evaluation, incl. after the UniPC corrector",
    "[conditioning]") {
  const TwoD g;
  for (ConditioningMode mode : {ConditioningMode::HeldClean, ConditioningMode::Replace}) {
    for (const char* name : {"unipc", "unipc-3-bh2", "dpm++2m", "ddim"}) {
      INFO(name << (mode == ConditioningMode::HeldClean ? " held clean" : " replace"));
      const SamplerConfig c = sampler_preset(name);
      const int batch = 8;
      SeededRandom rng(5);
      std::vector<uint8_t> mask(2 * batch, 0);
      std::vector<double> values(2 * batch, 0.0), x(2 * batch);
      for (int b = 0; b < batch; ++b) mask[2 * b] = 1, values[2 * b] = kY + 0.1 * b;
      PartialConditioning<double> pc(mode, mask, values, ReplaceNoise::Fixed, &rng);
      // Record e from the Initial projection: x[M] = α_0 y + σ_0 e.
      std::vector<double> e(batch, 0.0);
      int corrector_events = 0;
      Sampler<double> sampler(g.schedule, c, 2 * batch);
      SamplerHooks<double> hooks;
      hooks.xt = [&](double* xs, const XtInfo& info) {
        pc.apply(xs, info);
        if (info.event == XtEvent::Initial && mode == ConditioningMode::Replace)
          for (int b = 0; b < batch; ++b)
            e[b] = (xs[2 * b] - info.level.alpha * values[2 * b]) / info.level.sigma;
        corrector_events += info.event == XtEvent::AfterCorrector;
      };
      const GaussianModel& model =
          mode == ConditioningMode::HeldClean ? g.conditional : g.unconditional;
      int evaluations = 0;
      ModelFn<double> checked = [&](const double* xs, const Level& l, double* out) {
        ++evaluations;
        for (int b = 0; b < batch; ++b) {
          const double expect = mode == ConditioningMode::HeldClean
                                    ? values[2 * b]
                                    : l.alpha * values[2 * b] + l.sigma * e[b];
          CHECK(xs[2 * b] == Approx(expect).margin(1e-12));
        }
        model.predict(xs, l, out, 2 * batch);
      };
      rng.fill_normal(x.data(), x.size());
      sampler.run(x.data(), checked, &rng, hooks);
      CHECK(evaluations == c.num_steps);
      for (int b = 0; b < batch; ++b) CHECK(x[2 * b] == values[2 * b]);
      if (c.kind == SamplerKind::UniPC) CHECK(corrector_events == c.num_steps - 1);
    }
  }
}

TEST_CASE("held-clean conditioning in float through the real random source (Monte Carlo)",
          "[conditioning]") {
  const TwoD g;
  const int batch = 20000;
  SeededRandom rng(77);
  std::vector<uint8_t> mask(2 * batch, 0);
  std::vector<float> values(2 * batch, 0.0f), x(2 * batch);
  for (int b = 0; b < batch; ++b) mask[2 * b] = 1, values[2 * b] = float(kY);
  PartialConditioning<float> pc(ConditioningMode::HeldClean, mask, values);
  rng.fill_normal(x.data(), x.size());
  SamplerConfig c = sampler_preset("ddpm");
  c.num_steps = 100;
  Sampler<float> sampler(g.schedule, c, x.size());
  sampler.run(x.data(), g.conditional.fn<float>(x.size()), &rng,
              SamplerHooks<float>{nullptr, pc.hook()});
  double mean = 0;
  for (int b = 0; b < batch; ++b) mean += x[2 * b + 1];
  mean /= batch;
  CHECK(mean == Approx(kCondMean).margin(5 * 0.3 / std::sqrt(double(batch))));
}
