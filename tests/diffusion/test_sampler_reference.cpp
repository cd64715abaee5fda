// Samplers against the closed-form Gaussian test bed: the docs/design/samplers.md §9.4.3 reference
// outputs, exact means with a full covariance (§9.4.4), DDPM/DDIM moments (§9.4.7),
// the final-jump floor (§9.4.6) and the structural properties of the solvers.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "core/error.h"
#include "diffusion/gaussian_testbed.h"
#include "diffusion/sampler.h"

using namespace caslayout;
using namespace caslayout::diffusion;

namespace {

GaussianModel scalar_model(const Schedule& s, double mu = 1.0, double sd = 0.5,
                           PredictionType p = PredictionType::Epsilon) {
  Eigen::VectorXd m(1);
  m << mu;
  Eigen::MatrixXd c(1, 1);
  c << sd * sd;
  return GaussianModel(s, m, c, p);
}

SamplerConfig preset(const std::string& name, int steps) {
  SamplerConfig c = sampler_preset(name);
  c.num_steps = steps;
  return c;
}

// Zero noise: a stochastic sampler then returns the mean of its output law (affine model).
class ZeroRandom final : public RandomSource {
 public:
  void fill_normal(double* out, size_t n) override { std::fill(out, out + n, 0.0); }
  void fill_normal(float* out, size_t n) override { std::fill(out, out + n, 0.0f); }
  uint64_t uniform_index(uint64_t) override { return 0; }
};

}  // namespace

TEST_CASE("reference outputs of docs/design/samplers.md 9.4.3 to 1e-9, (k, c) to 1e-10",
          "[sampler][reference]") {
  const Schedule linear;
  ScheduleConfig cc;
  cc.kind = BetaSchedule::Cosine;
  const Schedule cosine(cc);
  const GaussianModel lin_model = scalar_model(linear), cos_model = scalar_model(cosine);
  struct Ref {
    const char* name;
    SamplerConfig config;
    bool cosine;
    double out[4], k, c;
  };
  SamplerConfig ddim = preset("ddim", 25);
  SamplerConfig smin = preset("dpm++2m", 25);
  smin.final_sigma = FinalSigma::SigmaMin;
  const Ref refs[] = {
      {"DDIM eta=0, N=25 leading",
       ddim,
       false,
       {0.326309462394, 0.995826900110, 1.352902866892, 1.888516817065},
       0.446344958477,
       0.995826900110},
      {"DPM++2M midpoint N=10",
       preset("dpm++2m", 10),
       false,
       {0.392238790180, 0.997436857846, 1.320209160601, 1.804367614734},
       0.403465378444,
       0.997436857846},
      {"DPM++2M midpoint N=25",
       preset("dpm++2m", 25),
       false,
       {0.265158912911, 0.996900917439, 1.387163319854, 1.972556923476},
       0.487828003019,
       0.996900917439},
      {"DPM++2M heun N=25",
       preset("dpm++2m-heun", 25),
       false,
       {0.259609253612, 0.996877512579, 1.390087250695, 1.979901857870},
       0.491512172645,
       0.996877512579},
      {"DPM++3M N=25",
       preset("dpm++3m", 25),
       false,
       {0.268582067142, 0.996915354081, 1.385359773781, 1.968026403332},
       0.485555524625,
       0.996915354081},
      {"DPM++2M N=25 final=sigma_min",
       smin,
       false,
       {0.118736225694, 0.996233611241, 1.464232216867, 2.166230125305},
       0.584998257032,
       0.996233611241},
      {"UniPC-2 bh2 N=15",
       preset("unipc-2-bh2", 15),
       false,
       {0.311319868661, 0.997095594377, 1.362842648092, 1.911463228665},
       0.457183817144,
       0.997095594377},
      {"UniPC-2 bh1 N=15",
       preset("unipc-2-bh1", 15),
       false,
       {0.293719368899, 0.997021366897, 1.372115765830, 1.934757364228},
       0.468867998665,
       0.997021366897},
      {"UniPC-3 bh2 N=15",
       preset("unipc-3-bh2", 15),
       false,
       {0.308815875589, 0.997085034160, 1.364161918731, 1.914777245588},
       0.458846105714,
       0.997085034160},
      {"UniPC-2 bh2 N=10",
       preset("unipc-2-bh2", 10),
       false,
       {0.385151437731, 0.997406967995, 1.323943250803, 1.813747675014},
       0.408170353509,
       0.997406967995},
      {"UniPC-2 bh2 N=15, cosine",
       preset("unipc-2-bh2", 15),
       true,
       {0.258798779444, 0.999975648623, 1.395269978853, 1.988211474196},
       0.494117912786,
       0.999975648623},
      {"DPM++2M N=25, cosine",
       preset("dpm++2m", 25),
       true,
       {0.250299902569, 0.999975369402, 1.399802285046, 1.999542658512},
       0.499783644555,
       0.999975369402},
  };
  for (const Ref& r : refs) {
    INFO(r.name);
    const Schedule& s = r.cosine ? cosine : linear;
    const GaussianModel& model = r.cosine ? cos_model : lin_model;
    std::vector<double> x = {-1.5, 0.0, 0.8, 2.0};
    Sampler<double> sampler(s, r.config, 4);
    sampler.run(x.data(), model.fn<double>(4));
    for (int i = 0; i < 4; ++i) CHECK(x[i] == Approx(r.out[i]).margin(1e-9));
    const AffineResponse kc = affine_response(sampler_pipeline(s, r.config, model));
    CHECK(kc.k == Approx(r.k).margin(1e-10));
    CHECK(kc.c == Approx(r.c).margin(1e-10));
  }
}

TEST_CASE("exact start reproduces the mean for every sampler and grid (3-D full covariance)",
          "[sampler][reference]") {
  const Schedule s;
  Eigen::VectorXd mu(3);
  mu << 1.0, -0.5, 0.25;
  Eigen::MatrixXd cov(3, 3);
  cov << 0.25, 0.10, -0.05, 0.10, 0.36, 0.08, -0.05, 0.08, 0.16;
  const GaussianModel model(s, mu, cov);
  std::vector<SamplerConfig> configs;
  for (const std::string& name : sampler_preset_names()) {
    SamplerConfig c = sampler_preset(name);
    if (c.kind == SamplerKind::Ddpm) c.num_steps = 100;
    configs.push_back(c);
  }
  for (Spacing sp : {Spacing::Leading, Spacing::Trailing, Spacing::Linspace, Spacing::LambdaUniform,
                     Spacing::Karras, Spacing::LogSnr})
    for (const char* name : {"dpm++2m", "dpm++3m", "unipc-3-bh2", "unipc-2-bh1"}) {
      SamplerConfig c = sampler_preset(name);
      c.spacing = sp;
      configs.push_back(c);
      if (sp != Spacing::LambdaUniform && sp != Spacing::Karras) {
        c.final_sigma = FinalSigma::SigmaMin;
        configs.push_back(c);
      }
    }
  for (const char* name : {"ddim", "ddpm"})
    for (Spacing sp : {Spacing::Leading, Spacing::Trailing, Spacing::Linspace}) {
      SamplerConfig c = preset(name, 20);
      c.spacing = sp;
      configs.push_back(c);
    }
  SamplerConfig eta = preset("ddim", 30);
  eta.eta = 0.5;
  eta.set_alpha_to_one = false;
  configs.push_back(eta);
  for (const SamplerConfig& c : configs) {
    INFO(describe(c));
    Sampler<double> sampler(s, c, 3);
    const Level first = sampler.grid().from.front(), last = sampler.grid().to.back();
    std::vector<double> x(3);
    for (int d = 0; d < 3; ++d) x[d] = first.alpha * mu[d];
    ZeroRandom zero;
    sampler.run(x.data(), model.fn<double>(3), &zero);
    for (int d = 0; d < 3; ++d) CHECK(std::fabs(x[d] - last.alpha * mu[d]) < 1e-10);
  }
}

TEST_CASE("DDPM and DDIM moments of 9.4.7 (exact propagation from N(0, 1))",
          "[sampler][reference]") {
  const Schedule s;
  const GaussianModel model = scalar_model(s);
  const GaussianLaw start{Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1)};
  auto law = [&](SamplerConfig c) {
    return exact_output_law(1, start, sampler_pipeline(s, c, model));
  };
  SamplerConfig small = preset("ddpm", 1000), large = preset("ddpm-large", 1000);
  CHECK(law(small).mean[0] == Approx(0.9999899101).margin(1e-10));
  CHECK(law(small).cov(0, 0) == Approx(0.2461252114).margin(1e-10));
  CHECK(law(large).cov(0, 0) == Approx(0.2507520750).margin(1e-10));
  small.num_steps = large.num_steps = 250;
  CHECK(law(small).cov(0, 0) == Approx(0.2360382096).margin(1e-10));
  CHECK(law(large).cov(0, 0) == Approx(0.2533272800).margin(1e-10));
  small.num_steps = large.num_steps = 50;
  CHECK(law(small).cov(0, 0) == Approx(0.1972451130).margin(1e-10));
  CHECK(law(large).cov(0, 0) == Approx(0.2675260098).margin(1e-10));
  SamplerConfig ddim = preset("ddim", 50);
  ddim.eta = 1.0;
  CHECK(law(ddim).cov(0, 0) == Approx(0.1972451130).margin(1e-10));  // = DDPM fixed_small
  ddim.eta = 0.5;
  CHECK(law(ddim).mean[0] == Approx(0.9989493870).margin(1e-10));
  CHECK(law(ddim).cov(0, 0) == Approx(0.2177635941).margin(1e-10));
}

TEST_CASE("exact output law agrees with Monte Carlo through the real random source",
          "[sampler][reference]") {
  const Schedule s;
  const GaussianModel model = scalar_model(s);
  SamplerConfig c = preset("ddpm-large", 40);
  const GaussianLaw start{Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1)};
  const GaussianLaw exact = exact_output_law(1, start, sampler_pipeline(s, c, model));
  const size_t n = 100000;
  std::vector<double> x(n);
  SeededRandom rng(2024);
  rng.fill_normal(x.data(), n);
  Sampler<double> sampler(s, c, n);
  sampler.run(x.data(), model.fn<double>(n), &rng);
  double mean = 0, var = 0;
  for (double v : x) mean += v;
  mean /= n;
  for (double v : x) var += (v - mean) * (v - mean);
  var /= n - 1;
  const double sd = std::sqrt(exact.cov(0, 0));
  CHECK(mean == Approx(exact.mean[0]).margin(5 * sd / std::sqrt(double(n))));
  CHECK(var == Approx(exact.cov(0, 0)).margin(5 * exact.cov(0, 0) * std::sqrt(2.0 / n)));
}

TEST_CASE("final-jump floor: exact flow map to n_last, then x0*", "[sampler][reference]") {
  const Schedule s;
  const double sd = 0.5;
  for (int n : {5, 15, 25, 100}) {
    const SamplerGrid g = build_grid(s, preset("dpm++2m", n));
    const Level first = g.from.front(), last = g.from.back();
    // x_last = α_l μ + sqrt(v_l/v_0)(x_0 - α_0 μ), then x0* = μ + α_l s² (x_last - α_l μ)/v_l.
    const double v0 = gaussian_marginal_var(first, sd), vl = gaussian_marginal_var(last, sd);
    const double k = std::sqrt(vl / v0) * last.alpha * sd * sd / vl;
    const double rel = k * k * v0 / (sd * sd) - 1;
    CHECK(rel == Approx(grid_floor_rel_var(last, sd)).margin(1e-12));
    CHECK(rel == Approx(-last.sigma * last.sigma /
                        (last.alpha * last.alpha * sd * sd + last.sigma * last.sigma)));
  }
  // The 4.5 table: s = 0.5 -17.7 % / -7.6 %, s = 1 -5.1 % / -2.0 %, s = 0.1 -84 % / -67 % (N = 15 /
  // 25).
  const Level l15 = build_grid(s, preset("dpm++2m", 15)).from.back();
  const Level l25 = build_grid(s, preset("dpm++2m", 25)).from.back();
  CHECK(grid_floor_rel_var(l15, 0.5) == Approx(-0.177).margin(5e-4));
  CHECK(grid_floor_rel_var(l25, 0.5) == Approx(-0.076).margin(5e-4));
  CHECK(grid_floor_rel_var(l15, 1.0) == Approx(-0.051).margin(5e-4));
  CHECK(grid_floor_rel_var(l25, 1.0) == Approx(-0.020).margin(5e-4));
  CHECK(grid_floor_rel_var(l15, 0.1) == Approx(-0.84).margin(5e-3));
  CHECK(grid_floor_rel_var(l25, 0.1) == Approx(-0.67).margin(5e-3));
}

TEST_CASE("x0 and v prediction give the epsilon results; float tracks double", "[sampler]") {
  const Schedule s;
  for (const char* name : {"ddim", "dpm++2m", "dpm++3m", "unipc", "unipc-3-bh1"}) {
    INFO(name);
    std::vector<double> ref;
    for (PredictionType p : {PredictionType::Epsilon, PredictionType::X0, PredictionType::V}) {
      const GaussianModel model = scalar_model(s, 1.0, 0.5, p);
      SamplerConfig c = sampler_preset(name);
      c.prediction = p;
      std::vector<double> x = {-1.5, 0.0, 0.8, 2.0};
      Sampler<double> sampler(s, c, 4);
      sampler.run(x.data(), model.fn<double>(4));
      if (ref.empty()) ref = x;
      for (int i = 0; i < 4; ++i) CHECK(x[i] == Approx(ref[i]).margin(1e-10));
      std::vector<float> xf = {-1.5f, 0.0f, 0.8f, 2.0f};
      Sampler<float> fs(s, c, 4);
      fs.run(xf.data(), model.fn<float>(4));
      for (int i = 0; i < 4; ++i) CHECK(xf[i] == Approx(ref[i]).margin(2e-5));
    }
  }
}

TEST_CASE("stochastic samplers: seeded, deterministic, noise only while n > 0", "[sampler]") {
  const Schedule s;
  const GaussianModel model = scalar_model(s);
  const size_t n = 256;
  auto run = [&](SamplerConfig c, uint64_t seed) {
    SeededRandom rng(seed);
    std::vector<double> x(n);
    rng.fill_normal(x.data(), n);
    Sampler<double> sampler(s, c, n);
    sampler.run(x.data(), model.fn<double>(n), &rng);
    return x;
  };
  const SamplerConfig c = preset("ddpm", 100);
  CHECK(run(c, 1) == run(c, 1));
  CHECK(run(c, 1) != run(c, 2));
  // Count normal fills: a leading list ends at n = 0 (no noise there), trailing ends at 99.
  struct Counter final : RandomSource {
    int fills = 0;
    void fill_normal(double* o, size_t k) override { std::fill(o, o + k, 0.0), ++fills; }
    void fill_normal(float* o, size_t k) override { std::fill(o, o + k, 0.0f), ++fills; }
    uint64_t uniform_index(uint64_t) override { return 0; }
  };
  for (Spacing sp : {Spacing::Leading, Spacing::Trailing}) {
    SamplerConfig d = preset("ddpm-large", 10);
    d.spacing = sp;
    Counter counter;
    std::vector<double> x(4, 0.0);
    Sampler<double> sampler(s, d, 4);
    sampler.run(x.data(), model.fn<double>(4), &counter);
    CHECK(counter.fills == (sp == Spacing::Leading ? 9 : 10));
  }
  // A stochastic sampler without a random source is a programming error.
  Sampler<double> sampler(s, c, 4);
  std::vector<double> x(4, 0.0);
  CHECK_THROWS_AS(sampler.run(x.data(), model.fn<double>(4)), InternalError);
}

TEST_CASE("multistep solvers: one model call per step, the corrector reuses it", "[sampler]") {
  const Schedule s;
  const GaussianModel model = scalar_model(s);
  for (const std::string& name : sampler_preset_names()) {
    SamplerConfig c = sampler_preset(name);
    if (c.kind == SamplerKind::Ddpm) continue;
    int calls = 0;
    ModelFn<double> counted = [&](const double* x, const Level& l, double* o) {
      ++calls;
      model.predict(x, l, o, 2);
    };
    std::vector<double> x = {0.3, -1.0};
    Sampler<double> sampler(s, c, 2);
    sampler.run(x.data(), counted);
    CHECK(calls == c.num_steps);
    CHECK(sampler.evaluations_per_run() == c.num_steps);
  }
  // Disabling every corrector gives UniP (= DPM++2M for order 2, bh2).
  SamplerConfig all_off = sampler_preset("unipc");
  for (int i = 0; i < all_off.num_steps; ++i) all_off.disable_corrector.push_back(i);
  SamplerConfig dpm = preset("dpm++2m", 15);
  const AffineResponse a = affine_response(sampler_pipeline(s, all_off, model));
  const AffineResponse b = affine_response(sampler_pipeline(s, dpm, model));
  CHECK(a.k == Approx(b.k).margin(1e-12));
  CHECK(a.c == Approx(b.c).margin(1e-12));
}

TEST_CASE("bh1 with final sigma 0 is finite for every order and step count (6.6)", "[sampler]") {
  const Schedule s;
  const GaussianModel model = scalar_model(s);
  for (int order = 1; order <= 3; ++order)
    for (int n = 5; n <= 25; n += 5)
      for (bool lof : {true, false}) {
        SamplerConfig c = sampler_preset("unipc-" + std::to_string(order) + "-bh1");
        c.num_steps = n;
        c.lower_order_final = lof;
        std::vector<double> x = {-1.5, 0.0, 0.8, 2.0};
        Sampler<double> sampler(s, c, 4);
        sampler.run(x.data(), model.fn<double>(4));
        for (double v : x) CHECK(std::isfinite(v));
      }
}

TEST_CASE("x0 clipping bounds the DDPM/DDIM sample", "[sampler]") {
  const Schedule s;
  const GaussianModel model = scalar_model(s, 3.0, 0.5);  // data far outside [-1, 1]
  for (const char* name : {"ddim", "ddpm"}) {
    SamplerConfig c = preset(name, 50);
    c.clip_x0 = true;
    c.clip_range = 1.0;
    SeededRandom rng(1);
    std::vector<double> x(64);
    rng.fill_normal(x.data(), 64);
    Sampler<double> sampler(s, c, 64);
    sampler.run(x.data(), model.fn<double>(64), &rng);
    for (double v : x) CHECK(std::fabs(v) <= 1.0 + 1e-12);
  }
}
