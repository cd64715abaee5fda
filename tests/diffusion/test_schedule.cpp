// Noise schedules against docs/design/samplers.md §2 (tables to their printed digits) and the
// level identities every sampler relies on.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/error.h"
#include "diffusion/schedule.h"

using namespace caslayout;
using namespace caslayout::diffusion;

namespace {
// |a - b| <= half a unit of the reference's last printed digit.
void check_printed(double measured, double reference, double half_ulp) {
  INFO("measured " << measured << " reference " << reference);
  CHECK(std::fabs(measured - reference) <= half_ulp * 1.0001);
}
Schedule cosine() {
  ScheduleConfig c;
  c.kind = BetaSchedule::Cosine;
  return Schedule(c);
}
}  // namespace

TEST_CASE("linear schedule matches the docs/design/samplers.md 2.1 table", "[schedule]") {
  const Schedule s;
  REQUIRE(s.num_train_steps() == 1000);
  struct Row {
    int n;
    double beta, alpha_bar, alpha, sigma, lambda;
  };
  const Row rows[] = {
      {0, 1.0000e-4, 0.99990000, 0.99995000, 0.01000000, 4.60512},
      {40, 8.9680e-4, 0.97976692, 0.98983177, 0.14224302, 1.94000},
      {67, 1.4346e-3, 0.94913635, 0.97423629, 0.22552971, 1.46320},
      {100, 2.0920e-3, 0.89514159, 0.94611923, 0.32381848, 1.07219},
      {499, 1.0040e-2, 0.07858724, 0.28033416, 0.95990247, -1.23085},
  };
  for (const Row& r : rows) {
    INFO("n = " << r.n);
    check_printed(s.beta(r.n), r.beta, 0.5e-4 * std::pow(10, std::floor(std::log10(r.beta)) + 0));
    check_printed(s.alpha_bar(r.n), r.alpha_bar, 0.5e-8);
    check_printed(s.alpha(r.n), r.alpha, 0.5e-8);
    check_printed(s.sigma(r.n), r.sigma, 0.5e-8);
    check_printed(s.lambda(r.n), r.lambda, 0.5e-5);
  }
  // n = 999: ᾱ = 4.035830e-5, α = 0.00635282, σ = 0.99997982, λ = -5.05884
  check_printed(s.beta(999), 0.02, 1e-15);
  check_printed(s.alpha_bar(999), 4.035830e-5, 0.5e-11);
  check_printed(s.alpha(999), 0.00635282, 0.5e-8);
  check_printed(s.sigma(999), 0.99997982, 0.5e-8);
  check_printed(s.lambda(999), -5.05884, 0.5e-5);
  // 1-based quotes (InstructScene): ᾱ_100 = 0.897, ᾱ_250 = 0.524, ᾱ_500 = 0.0786, ᾱ_750 = 3.35e-3.
  check_printed(s.alpha_bar(99), 0.897, 0.5e-3);
  check_printed(s.alpha_bar(249), 0.524, 0.5e-3);
  check_printed(s.alpha_bar(499), 0.0786, 0.5e-4);
  check_printed(s.alpha_bar(749), 3.35e-3, 0.5e-5);
}

TEST_CASE("cosine schedule: one clipped beta and the 2.2 reference values", "[schedule]") {
  const Schedule s = cosine();
  int clipped = 0;
  double max_unclipped = 0;
  for (int n = 0; n < 1000; ++n) {
    if (s.beta(n) == 0.999) {
      ++clipped;
      CHECK(n == 999);
    } else {
      max_unclipped = std::max(max_unclipped, s.beta(n));
    }
  }
  CHECK(clipped == 1);
  check_printed(max_unclipped, 0.7499993929, 0.5e-10);
  check_printed(s.beta(998), 0.75, 1e-6);
  check_printed(s.alpha_bar(0), 0.99995872, 0.5e-8);
  check_printed(s.alpha_bar(67), 0.98619233, 0.5e-8);
  check_printed(s.alpha_bar(499), 0.49384359, 0.5e-8);
  check_printed(s.alpha_bar(998), 2.42877e-6, 0.5e-11);
  check_printed(s.alpha_bar(999), 2.42877e-9, 0.5e-14);
  check_printed(s.lambda(999), -9.91794, 0.5e-5);
}

TEST_CASE("scaled_linear squares a linspace of square roots", "[schedule]") {
  ScheduleConfig c;
  c.kind = BetaSchedule::ScaledLinear;
  c.beta_start = 0.00085;
  c.beta_end = 0.012;
  const Schedule s(c);
  CHECK(s.beta(0) == Approx(0.00085).epsilon(1e-12));
  CHECK(s.beta(999) == Approx(0.012).epsilon(1e-12));
  const double mid = std::sqrt(0.00085) + 500 * (std::sqrt(0.012) - std::sqrt(0.00085)) / 999;
  CHECK(s.beta(500) == Approx(mid * mid).epsilon(1e-12));
}

TEST_CASE("levels: identities, conversions and interpolation", "[schedule]") {
  const Schedule s;
  for (int n : {0, 1, 40, 500, 998, 999}) {
    const Level l = s.level(n);
    CHECK(l.alpha * l.alpha + l.sigma * l.sigma == Approx(1).margin(1e-15));
    CHECK(l.lambda == Approx(std::log(l.alpha) - std::log(l.sigma)).margin(1e-12));
    CHECK(l.log_alpha_bar == Approx(2 * std::log(l.alpha)).margin(1e-14));
    CHECK(l.timestep == n);
    // Back from the VE sigma.
    const Level v = Schedule::level_from_vs(l.sigma / l.alpha, n);
    CHECK(v.alpha == Approx(l.alpha).epsilon(1e-13));
    CHECK(v.sigma == Approx(l.sigma).epsilon(1e-13));
    const Level w = Schedule::level_from_lambda(l.lambda, n);
    CHECK(w.alpha == Approx(l.alpha).epsilon(1e-12));
    // diffusers' _sigma_to_t returns the grid index at grid sigmas.
    CHECK(s.timestep_from_vs(l.sigma / l.alpha) == Approx(n).margin(1e-9));
  }
  const Level clean = s.level(-1);
  CHECK(clean.clean());
  CHECK(clean.alpha == 1.0);
  CHECK(std::isinf(Schedule::level_from_vs(0, -1).lambda));  // λ = +∞ at σ = 0
  // Halfway in log vs between two grid points lands halfway in index.
  const double lv =
      0.5 * (std::log(s.sigma(10) / s.alpha(10)) + std::log(s.sigma(11) / s.alpha(11)));
  CHECK(s.timestep_from_vs(std::exp(lv)) == Approx(10.5).margin(1e-12));
  CHECK(s.timestep_from_vs(1e-30) == 0.0);
  CHECK(s.timestep_from_vs(1e30) == 999.0);
  CHECK(s.count_lambda_at_least(-1e300) == 1000);
  CHECK(s.count_lambda_at_least(s.lambda(499)) == 500);
  CHECK_THROWS_AS(s.level(1000), InternalError);
}

TEST_CASE("DDPM posterior: the full chain recovers beta_n and the eps form of the mean",
          "[schedule]") {
  const Schedule s;
  for (int n : {1, 40, 500, 999}) {
    const Level t = s.level(n), p = s.level(n - 1);
    const Posterior post = ddpm_posterior(t, p);
    CHECK(post.beta == Approx(s.beta(n)).epsilon(1e-12));
    CHECK(post.posterior_var ==
          Approx((1 - s.alpha_bar(n - 1)) / (1 - s.alpha_bar(n)) * s.beta(n)).epsilon(1e-12));
    // μ = c0 x0̂ + ct x equals (x - β/σ_t ε)/sqrt(1-β) when x0̂ comes from ε.
    const double x = 0.7, eps = -1.3;
    const double x0 = (x - t.sigma * eps) / t.alpha;
    const double mu = post.c0 * x0 + post.ct * x;
    CHECK(mu == Approx((x - s.beta(n) / t.sigma * eps) / std::sqrt(1 - s.beta(n))).epsilon(1e-12));
  }
  // To the clean level: μ = x0̂ and the posterior variance vanishes (clamped at 1e-20).
  const Posterior last = ddpm_posterior(s.level(0), s.level(-1));
  CHECK(last.c0 == Approx(1).epsilon(1e-14));
  CHECK(last.ct == 0.0);
  CHECK(last.posterior_var == 1e-20);
}

TEST_CASE("schedule options: parsing, time-input conventions, bad configs", "[schedule]") {
  CHECK(parse_beta_schedule("cosine") == BetaSchedule::Cosine);
  CHECK(parse_beta_schedule("linear") == BetaSchedule::Linear);
  CHECK_THROWS_WITH(parse_beta_schedule("quadratic"), Catch::Contains("quadratic"));
  CHECK(network_time(TimeInput::Index, 67, 1000) == 67);
  CHECK(network_time(TimeInput::IndexOverT, 67, 1000) == Approx(0.067));
  CHECK(network_time(TimeInput::IndexPlusOneOverT, 999, 1000) == Approx(1.0));
  CHECK(parse_time_input(to_string(TimeInput::IndexPlusOneOverT)) == TimeInput::IndexPlusOneOverT);
  CHECK_THROWS_AS(parse_time_input("seconds"), InputError);
  ScheduleConfig bad;
  bad.num_train_steps = 1;
  CHECK_THROWS_AS(Schedule(bad), InputError);
  ScheduleConfig inverted;
  inverted.beta_start = 0.03;
  CHECK_THROWS_WITH(Schedule(inverted), Catch::Contains("beta_start <= beta_end"));
  ScheduleConfig small;
  small.num_train_steps = 50;
  const Schedule s50(small);
  CHECK(s50.beta(49) == Approx(0.02));
  CHECK(s50.alpha_bar(49) < s50.alpha_bar(0));
}
