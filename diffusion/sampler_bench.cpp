#include "diffusion/sampler_bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>

#include "core/error.h"
#include "diffusion/gaussian_testbed.h"
#include "diffusion/sampler.h"

namespace caslayout::diffusion {

namespace {

// A reference value as printed in docs/design/samplers.md ("-7.10e-01", "+0.65%"); printed
// digits only, so the value is exact to half a unit of its last digit.
double parse_reference(const std::string& text, double* half_ulp = nullptr) {
  std::string t = text;
  const bool percent = !t.empty() && t.back() == '%';
  if (percent) t.pop_back();
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  CL_CHECK(end && *end == '\0', "bad reference literal ", text);
  if (half_ulp) {
    const size_t e = t.find_first_of("eE");
    const std::string mantissa = t.substr(0, e);
    const size_t dot = mantissa.find('.');
    const int decimals = dot == std::string::npos ? 0 : int(mantissa.size() - dot - 1);
    const int exponent = e == std::string::npos ? 0 : std::atoi(t.c_str() + e + 1);
    *half_ulp = 0.5 * std::pow(10.0, exponent - decimals) / (percent ? 100 : 1);
  }
  return percent ? v / 100 : v;
}

Schedule linear_schedule() { return Schedule(ScheduleConfig{}); }
Schedule cosine_schedule() {
  ScheduleConfig c;
  c.kind = BetaSchedule::Cosine;
  return Schedule(c);
}

GaussianModel scalar_model(const Schedule& schedule, double mu, double s, GaussianTime time) {
  Eigen::VectorXd m(1);
  m << mu;
  Eigen::MatrixXd c(1, 1);
  c << s * s;
  return GaussianModel(schedule, m, c, PredictionType::Epsilon, time);
}

SamplerConfig preset(const std::string& name, int steps) {
  SamplerConfig c = sampler_preset(name);
  c.num_steps = steps;
  return c;
}

// relVar = Var_out/s² - 1 for a deterministic sampler started from the exact
// marginal at its first grid point (docs/design/samplers.md §9.2: exact start, affine trick).
double exact_start_rel_var(const Schedule& schedule, const SamplerConfig& config, double mu,
                           double s, GaussianTime time = GaussianTime::Level) {
  const GaussianModel model = scalar_model(schedule, mu, s, time);
  const AffineResponse r = affine_response(sampler_pipeline(schedule, config, model));
  const Level first = build_grid(schedule, config).from[0];
  return r.k * r.k * gaussian_marginal_var(first, s) / (s * s) - 1;
}

// relVar from x_T ~ N(0, 1), exact moments (stochastic samplers).
double standard_start_rel_var(const Schedule& schedule, const SamplerConfig& config, double mu,
                              double s) {
  const GaussianModel model = scalar_model(schedule, mu, s, GaussianTime::Level);
  const GaussianLaw start{Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1)};
  const GaussianLaw law = exact_output_law(1, start, sampler_pipeline(schedule, config, model));
  return law.cov(0, 0) / (s * s) - 1;
}

BenchRow make_row(const std::string& name, const std::vector<std::string>& columns,
                  const std::vector<double>& measured, const std::vector<std::string>& refs) {
  BenchRow row;
  row.sampler = name;
  for (size_t k = 0; k < columns.size(); ++k) {
    BenchCell cell;
    cell.column = columns[k];
    cell.measured = measured[k];
    if (k < refs.size() && !refs[k].empty()) {
      cell.reference = parse_reference(refs[k], &cell.half_ulp);
      cell.has_reference = true;
    }
    row.cells.push_back(cell);
  }
  return row;
}

std::vector<std::string> step_columns(const std::vector<int>& steps) {
  std::vector<std::string> cols;
  for (int n : steps) cols.push_back("N=" + std::to_string(n));
  return cols;
}

BenchTable table_a() {
  const Schedule sch = linear_schedule();
  const std::vector<int> steps = {5, 10, 15, 20, 25, 50, 100};
  BenchTable t{"A",
               "diffusers defaults (linspace, final sigma 0, lower_order_final; DDIM leading), "
               "linear beta, mu = 1, s = 0.5, exact start",
               "relVar = Var_out/s^2 - 1",
               {}};
  struct Spec {
    std::string name, preset;
    FinalSigma final_sigma;
    std::vector<std::string> refs;
  };
  const std::vector<Spec> specs = {
      {"DDIM eta=0",
       "ddim",
       FinalSigma::Zero,
       {"-7.10e-01", "-4.40e-01", "-3.14e-01", "-2.48e-01", "-2.03e-01", "-1.07e-01", "-5.53e-02"}},
      {"DPM++2M midpoint",
       "dpm++2m",
       FinalSigma::Zero,
       {"-7.08e-01", "-3.49e-01", "-1.76e-01", "-9.02e-02", "-4.81e-02", "-9.22e-04", "+1.34e-03"}},
      {"DPM++2M heun",
       "dpm++2m-heun",
       FinalSigma::Zero,
       {"-7.04e-01", "-3.36e-01", "-1.59e-01", "-7.40e-02", "-3.37e-02", "+5.89e-03", "+3.58e-03"}},
      {"DPM++3M",
       "dpm++3m",
       FinalSigma::Zero,
       {"-7.06e-01", "-3.35e-01", "-1.48e-01", "-8.30e-02", "-5.70e-02", "-2.43e-02", "-9.73e-03"}},
      {"UniPC-2 bh2",
       "unipc-2-bh2",
       FinalSigma::Zero,
       {"-7.01e-01", "-3.34e-01", "-1.64e-01", "-8.42e-02", "-4.70e-02", "-7.37e-03", "-3.23e-03"}},
      {"UniPC-2 bh1",
       "unipc-2-bh1",
       FinalSigma::Zero,
       {"-6.91e-01", "-2.97e-01", "-1.21e-01", "-4.30e-02", "-1.21e-02", "+6.06e-03", "+2.43e-04"}},
      {"UniPC-3 bh2",
       "unipc-3-bh2",
       FinalSigma::Zero,
       {"-7.01e-01", "-3.29e-01", "-1.58e-01", "-8.07e-02", "-4.73e-02", "-1.41e-02", "-6.47e-03"}},
      // UniP-2 without corrector is DPM++2M midpoint (docs/design/samplers.md §6.2).
      {"UniP-2 (no corrector)",
       "unip-2",
       FinalSigma::Zero,
       {"-7.08e-01", "-3.49e-01", "-1.76e-01", "-9.02e-02", "-4.81e-02", "-9.22e-04", "+1.34e-03"}},
      {"DPM++2M final=sigma_min",
       "dpm++2m",
       FinalSigma::SigmaMin,
       {"-6.90e-01", "-3.31e-01", "+7.06e-01", "+5.07e-01", "+3.69e-01", "+1.11e-01", "+2.82e-02"}},
      {"UniPC-2 final=sigma_min",
       "unipc-2-bh2",
       FinalSigma::SigmaMin,
       {"-6.83e-01", "-3.15e-01", "-1.49e-01", "-7.27e-02", "-3.77e-02", "-2.42e-03", "-1.84e-04"}},
  };
  for (const Spec& sp : specs) {
    std::vector<double> m;
    for (int n : steps) {
      SamplerConfig c = preset(sp.preset, n);
      c.final_sigma = sp.final_sigma;
      m.push_back(exact_start_rel_var(sch, c, 1.0, 0.5));
    }
    t.rows.push_back(make_row(sp.name, step_columns(steps), m, sp.refs));
  }
  std::vector<double> floor;
  for (int n : steps) {
    const SamplerGrid g = build_grid(sch, preset("dpm++2m", n));
    floor.push_back(grid_floor_rel_var(g.from.back(), 0.5));
  }
  t.rows.push_back(make_row(
      "grid floor (exact ODE, then x0 jump)", step_columns(steps), floor,
      {"-6.77e-01", "-3.19e-01", "-1.77e-01", "-1.10e-01", "-7.63e-02", "-2.46e-02", "-8.72e-03"}));
  return t;
}

BenchTable table_a_variants(bool cosine) {
  const Schedule sch = cosine ? cosine_schedule() : linear_schedule();
  const double s = cosine ? 0.5 : 1.0;
  const std::vector<int> steps =
      cosine ? std::vector<int>{10, 15, 25} : std::vector<int>{10, 15, 25, 50};
  BenchTable t{
      cosine ? "A-cosine" : "A-s1",
      cosine ? "Table A settings, cosine beta, s = 0.5" : "Table A settings, linear beta, s = 1.0",
      "relVar = Var_out/s^2 - 1",
      {}};
  struct Spec {
    std::string name, preset;
    std::vector<std::string> refs;
  };
  const std::vector<Spec> specs =
      cosine ? std::vector<Spec>{{"DPM++2M", "dpm++2m", {"-9.8%", "-2.9%", "-0.09%"}},
                                 {"UniPC-2 bh2", "unipc-2-bh2", {"-7.6%", "-2.3%", "-0.42%"}},
                                 {"DDIM eta=0", "ddim", {"-26%", "-18%", "-11.5%"}}}
             : std::vector<Spec>{
                   {"DPM++2M", "dpm++2m", {"-10.4%", "-2.2%", "+0.65%", "+0.52%"}},
                   {"UniPC-2 bh2", "unipc-2-bh2", {"-7.5%", "-1.4%", "+0.15%", "+0.04%"}},
                   {"DDIM eta=0", "ddim", {"-31%", "-22%", "-14%", "-7%"}}};
  for (const Spec& sp : specs) {
    std::vector<double> m;
    for (int n : steps) m.push_back(exact_start_rel_var(sch, preset(sp.preset, n), 1.0, s));
    t.rows.push_back(make_row(sp.name, step_columns(steps), m, sp.refs));
  }
  return t;
}

BenchTable table_b() {
  const Schedule sch = linear_schedule();
  const std::vector<int> steps = {50, 100, 250, 1000};
  BenchTable t{"B",
               "stochastic samplers, leading spacing, exact moments from x_T ~ N(0, 1) "
               "(DDIM eta=0: exact start, as Table A)",
               "relVar = Var_out/s^2 - 1",
               {}};
  struct Spec {
    std::string name, preset;
    DdpmVariance variance;
    double eta;
    std::vector<std::string> refs;
  };
  const std::vector<Spec> specs = {
      {"DDPM fixed_small",
       "ddpm",
       DdpmVariance::FixedSmall,
       0,
       {"-2.11e-01", "-1.23e-01", "-5.58e-02", "-1.55e-02"}},
      {"DDPM fixed_large",
       "ddpm",
       DdpmVariance::FixedLarge,
       0,
       {"+7.01e-02", "+3.42e-02", "+1.33e-02", "+3.01e-03"}},
      {"DDIM eta=1",
       "ddim",
       DdpmVariance::FixedSmall,
       1,
       {"-2.11e-01", "-1.23e-01", "-5.58e-02", "-1.55e-02"}},
      {"DDIM eta=0",
       "ddim",
       DdpmVariance::FixedSmall,
       0,
       {"-1.07e-01", "-5.53e-02", "-2.28e-02", "-6.04e-03"}},
  };
  for (const Spec& sp : specs) {
    std::vector<double> m;
    for (int n : steps) {
      SamplerConfig c = preset(sp.preset, n);
      c.variance = sp.variance;
      c.eta = sp.eta;
      // The doc's DDIM eta=0 row is Table A's (exact start): from N(0, 1) it is 3e-5 lower at N =
      // 1000.
      m.push_back(sp.eta == 0 && sp.preset == "ddim" ? exact_start_rel_var(sch, c, 1.0, 0.5)
                                                     : standard_start_rel_var(sch, c, 1.0, 0.5));
    }
    t.rows.push_back(make_row(sp.name, step_columns(steps), m, sp.refs));
  }
  return t;
}

BenchTable table_c() {
  const Schedule sch = linear_schedule();
  const std::vector<int> steps = {10, 20, 40, 80, 160};
  BenchTable t{
      "C",
      "pure discretisation error: grid uniform in lambda over n = 999..0, continuous levels, "
      "final = sigma_min, lower_order_final off",
      "|k/k_exact - 1|",
      {}};
  struct Spec {
    std::string name, preset;
    bool exact_d2, lower_order_final;
    std::vector<std::string> refs;
    std::string order;
  };
  const std::vector<Spec> specs = {
      {"DDIM (= DPM++1 = UniP-1)",
       "dpm++1",
       false,
       false,
       {"2.14e-01", "1.14e-01", "5.86e-02", "2.97e-02", "1.50e-02"},
       "0.99"},
      {"DPM++2M midpoint",
       "dpm++2m",
       false,
       false,
       {"3.31e-02", "1.32e-02", "3.57e-03", "9.06e-04", "2.27e-04"},
       "1.99"},
      {"DPM++2M heun",
       "dpm++2m-heun",
       false,
       false,
       {"9.06e-02", "2.58e-02", "6.33e-03", "1.55e-03", "3.84e-04"},
       "2.02"},
      {"DPM++3M (diffusers/original)",
       "dpm++3m",
       false,
       false,
       {"6.49e-02", "7.68e-03", "1.43e-03", "3.22e-04", "7.76e-05"},
       "2.05"},
      {"DPM++3M with D2 doubled",
       "dpm++3m",
       true,
       false,
       {"5.46e-02", "2.94e-03", "1.86e-04", "1.16e-05", "7.34e-07"},
       "3.99"},
      {"UniPC-1 (DDIM + UniC-1)",
       "unipc-1-bh2",
       false,
       false,
       {"1.39e-01", "4.13e-02", "1.08e-02", "2.73e-03", "6.84e-04"},
       "2.00"},
      {"UniPC-2 bh1",
       "unipc-2-bh1",
       false,
       false,
       {"1.90e-01", "1.98e-02", "2.28e-03", "2.72e-04", "3.31e-05"},
       "3.04"},
      {"UniPC-2 bh2",
       "unipc-2-bh2",
       false,
       false,
       {"4.47e-02", "8.31e-03", "1.14e-03", "1.46e-04", "1.83e-05"},
       "2.99"},
      {"UniPC-3 bh2",
       "unipc-3-bh2",
       false,
       false,
       {"1.15e-02", "2.17e-04", "6.91e-05", "6.96e-06", "5.13e-07"},
       "3.76"},
      {"UniPC-2 bh2 + lower_order_final",
       "unipc-2-bh2",
       false,
       true,
       {"3.79e-02", "8.18e-03", "1.12e-03", "1.42e-04", "1.75e-05"},
       "3.02"},
  };
  const double s = 0.5;
  const double k_exact =
      std::sqrt(gaussian_marginal_var(sch.level(0), s) / gaussian_marginal_var(sch.level(999), s));
  const GaussianModel model = scalar_model(sch, 1.0, s, GaussianTime::Level);
  for (const Spec& sp : specs) {
    std::vector<double> m;
    for (int n : steps) {
      SamplerConfig c = preset(sp.preset, n);
      c.spacing = Spacing::LogSnr;
      c.final_sigma = FinalSigma::SigmaMin;
      c.lower_order_final = sp.lower_order_final;
      c.dpm3m_exact_d2 = sp.exact_d2;
      m.push_back(std::fabs(affine_response(sampler_pipeline(sch, c, model)).k / k_exact - 1));
    }
    BenchRow row = make_row(sp.name, step_columns(steps), m, sp.refs);
    row.has_order = true;
    row.order = std::log2(m[3] / m[4]);
    row.order_reference = parse_reference(sp.order);
    t.rows.push_back(row);
  }
  return t;
}

BenchTable table_d() {
  const Schedule sch = linear_schedule();
  const std::vector<std::string> cols = {"linspace", "leading", "trailing", "lu", "karras"};
  const std::vector<Spacing> spacings = {Spacing::Linspace, Spacing::Leading, Spacing::Trailing,
                                         Spacing::LambdaUniform, Spacing::Karras};
  BenchTable t{
      "D",
      "grid choice at low N (final sigma 0, linear beta, s = 0.5; lu/karras round the network "
      "timestep)",
      "relVar = Var_out/s^2 - 1",
      {}};
  struct Spec {
    std::string name, preset;
    int steps;
    std::vector<std::string> refs;
  };
  const std::vector<Spec> specs = {
      {"DPM++2M N=15",
       "dpm++2m",
       15,
       {"-1.76e-01", "-1.50e-01", "-1.71e-01", "+4.88e-02", "+1.76e-01"}},
      {"DPM++2M N=25",
       "dpm++2m",
       25,
       {"-4.81e-02", "-4.09e-02", "-4.35e-02", "+1.91e-02", "+6.47e-02"}},
      {"UniPC-2 bh2 N=15",
       "unipc-2-bh2",
       15,
       {"-1.64e-01", "-1.39e-01", "-1.59e-01", "+4.34e-02", "+1.90e-01"}},
      {"UniPC-3 bh2 N=25",
       "unipc-3-bh2",
       25,
       {"-4.73e-02", "-4.20e-02", "-4.30e-02", "-1.64e-05", "-2.44e-02"}},
  };
  for (const Spec& sp : specs) {
    std::vector<double> m;
    for (Spacing spacing : spacings) {
      SamplerConfig c = preset(sp.preset, sp.steps);
      c.spacing = spacing;
      m.push_back(exact_start_rel_var(sch, c, 1.0, 0.5, GaussianTime::Timestep));
    }
    t.rows.push_back(make_row(sp.name, cols, m, sp.refs));
  }
  return t;
}

}  // namespace

double BenchTable::max_abs_diff() const {
  double worst = 0;
  for (const BenchRow& r : rows)
    for (const BenchCell& c : r.cells)
      if (c.has_reference) worst = std::max(worst, std::fabs(c.measured - c.reference));
  return worst;
}

std::vector<BenchTable> gaussian_error_tables() {
  return {table_a(), table_a_variants(false), table_a_variants(true), table_b(), table_c(),
          table_d()};
}

namespace {

// Delegates to SeededRandom and accumulates the time spent drawing.
class TimedRandom final : public RandomSource {
 public:
  explicit TimedRandom(uint64_t seed) : rng_(seed) {}
  void fill_normal(double* out, size_t n) override {
    timed([&] { rng_.fill_normal(out, n); });
  }
  void fill_normal(float* out, size_t n) override {
    timed([&] { rng_.fill_normal(out, n); });
  }
  uint64_t uniform_index(uint64_t n) override { return rng_.uniform_index(n); }
  double seconds = 0;

  std::vector<double> fill_us;  // one entry per fill

 private:
  template <typename F>
  void timed(F&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    seconds += us * 1e-6;
    fill_us.push_back(us);
  }
  SeededRandom rng_;
};

}  // namespace

std::vector<StepCost> sampler_step_costs(int batch, int slots, int dims, int repeats) {
  CL_CHECK(batch > 0 && slots > 0 && dims > 0 && repeats > 0, "bad cost shape");
  using Clock = std::chrono::steady_clock;
  const size_t numel = size_t(batch) * slots * dims;
  const Schedule sch = linear_schedule();
  std::vector<StepCost> costs;
  std::vector<float> x(numel), x_init(numel);
  SeededRandom init(7);
  init.fill_normal(x_init.data(), numel);
  for (const std::string name :
       {"ddpm", "ddim", "dpm++2m", "dpm++3m", "unip-2", "unipc", "unipc-3-bh2"}) {
    const SamplerConfig config = sampler_preset(name);
    Sampler<float> sampler(sch, config, numel);
    // The sampler's own time of a step runs from the end of one model call to the start of
    // the next (conversion to x0, corrector, predictor, noise); the last step ends with run().
    std::vector<double> step_us;
    Clock::time_point prev_exit;
    bool have_prev = false;
    // A stand-in model: a contraction of x, so the state stays finite over 1000 steps.
    ModelFn<float> model = [&](const float* xt, const Level& level, float* out) {
      const Clock::time_point enter = Clock::now();
      if (have_prev)
        step_us.push_back(std::chrono::duration<double, std::micro>(enter - prev_exit).count());
      const float c = float(level.sigma);
      for (size_t i = 0; i < numel; ++i) out[i] = c * xt[i];
      have_prev = true;
      prev_exit = Clock::now();
    };
    StepCost cost;
    cost.sampler = name;
    cost.steps = sampler.evaluations_per_run();
    cost.numel = numel;
    // Enough runs for >= 200 timed steps; the first run (page faults, cold caches) is not counted.
    const int runs = std::max(repeats, (200 + cost.steps - 1) / cost.steps);
    std::vector<double> fill_us;
    for (int r = 0; r <= runs; ++r) {
      std::copy(x_init.begin(), x_init.end(), x.begin());
      TimedRandom rng(11 + r);
      if (r == 1) step_us.clear();
      have_prev = false;
      sampler.run(x.data(), model, &rng);
      step_us.push_back(
          std::chrono::duration<double, std::micro>(Clock::now() - prev_exit).count());
      if (r > 0) fill_us.insert(fill_us.end(), rng.fill_us.begin(), rng.fill_us.end());
    }
    // Median: robust to the preemptions of a shared machine.
    std::nth_element(step_us.begin(), step_us.begin() + step_us.size() / 2, step_us.end());
    cost.us_per_step = step_us[step_us.size() / 2];
    if (!fill_us.empty()) {
      std::nth_element(fill_us.begin(), fill_us.begin() + fill_us.size() / 2, fill_us.end());
      cost.noise_us_per_step =
          fill_us[fill_us.size() / 2] * double(fill_us.size()) / (double(runs) * cost.steps);
    }
    costs.push_back(cost);
  }
  return costs;
}

}  // namespace caslayout::diffusion
