// q_sample invariants and the pure-math training objective (masks, targets, t draws).
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"
#include "diffusion/objective.h"
#include "diffusion/schedule.h"

using namespace caslayout;
using namespace caslayout::diffusion;

TEST_CASE("q_sample: t -> 0 returns x0, the last level is almost pure noise",
          "[schedule][objective]") {
  const Schedule s;
  const std::vector<double> x0 = {0.9, -0.4, 0.0, 1.0}, eps = {1.0, -2.0, 0.5, 0.3};
  std::vector<double> xt(4);
  q_sample(s.level(-1), x0.data(), eps.data(), xt.data(), 4);
  CHECK(xt == x0);  // the clean level is exactly x0
  q_sample(s.level(0), x0.data(), eps.data(), xt.data(), 4);
  for (int i = 0; i < 4; ++i) CHECK(std::fabs(xt[i] - x0[i]) < 0.021);  // σ_0 = 0.01, α_0 = 0.99995
  CHECK(s.alpha_bar(999) < 5e-5);
  q_sample(s.level(999), x0.data(), eps.data(), xt.data(), 4);
  for (int i = 0; i < 4; ++i) CHECK(std::fabs(xt[i] - eps[i]) < 0.01);
  ScheduleConfig c;
  c.kind = BetaSchedule::Cosine;
  CHECK(Schedule(c).alpha_bar(999) < 1e-8);
}

TEST_CASE("objective: masks decide what is noised and weighted", "[objective]") {
  const Schedule s;
  // 2 samples x 4 values: [noised field, given field, padding slot, completion-kept]
  const std::vector<double> x0 = {0.5, 0.2, 0.0, -0.7, -0.5, 0.3, 0.0, 0.9};
  ObjectiveMasks m;
  m.noised = {1, 0, 1, 1, 1, 0, 1, 1};
  m.valid = {1, 1, 0, 1, 1, 1, 0, 1};
  m.kept = {0, 0, 0, 1, 0, 0, 0, 1};
  SeededRandom rng(3);
  ObjectiveBatch<double> b;
  make_training_batch(s, ObjectiveConfig{}, x0.data(), 2, 4, m, rng, &b);
  REQUIRE(b.t.size() == 2);
  CHECK(b.weighted_count == 2);
  for (int sample = 0; sample < 2; ++sample) {
    const Level l = s.level(b.t[sample]);
    const int j = 4 * sample;
    CHECK(b.weight[j] == 1);
    CHECK(b.x_t[j] == Approx(l.alpha * x0[j] + l.sigma * b.noise[j]).margin(1e-15));
    CHECK(b.target[j] == b.noise[j]);
    for (int k = 1; k < 4; ++k) {
      CHECK(b.weight[j + k] == 0);
      CHECK(b.x_t[j + k] == x0[j + k]);  // held clean
      CHECK(b.target[j + k] == 0);
    }
  }
  // Empty masks: everything noised and weighted.
  ObjectiveBatch<double> all;
  make_training_batch(s, ObjectiveConfig{}, x0.data(), 2, 4, ObjectiveMasks{}, rng, &all);
  CHECK(all.weighted_count == 8);
}

TEST_CASE("objective: x0 and v targets reconstruct x0 and eps", "[objective]") {
  const Schedule s;
  const size_t B = 16, D = 5;
  std::vector<float> x0(B * D);
  SeededRandom init(1);
  init.fill_normal(x0.data(), x0.size());
  for (PredictionType p : {PredictionType::Epsilon, PredictionType::X0, PredictionType::V}) {
    SeededRandom rng(9);
    ObjectiveConfig cfg;
    cfg.prediction = p;
    ObjectiveBatch<float> b;
    make_training_batch(s, cfg, x0.data(), B, D, ObjectiveMasks{}, rng, &b);
    for (size_t i = 0; i < B * D; ++i) {
      const Level l = s.level(b.t[i / D]);
      const float a = float(l.alpha), sg = float(l.sigma);
      float x0_hat, eps_hat;
      if (p == PredictionType::Epsilon) {
        eps_hat = b.target[i];
        x0_hat = (b.x_t[i] - sg * eps_hat) / a;
        CHECK(eps_hat == b.noise[i]);
        continue;  // x0 from ε is ill-conditioned at large t; the identity is exact above
      } else if (p == PredictionType::X0) {
        x0_hat = b.target[i];
        eps_hat = b.noise[i];
      } else {
        x0_hat = a * b.x_t[i] - sg * b.target[i];
        eps_hat = sg * b.x_t[i] + a * b.target[i];
      }
      CHECK(x0_hat == Approx(x0[i]).margin(1e-5));
      CHECK(eps_hat == Approx(b.noise[i]).margin(1e-5));
    }
  }
}

TEST_CASE("objective: t is uniform over [t_min, T), draws are seeded", "[objective]") {
  const Schedule s;
  const size_t B = 20000;
  std::vector<double> x0(B, 0.0);
  ObjectiveConfig cfg;
  cfg.t_min = 1;
  SeededRandom rng(5);
  ObjectiveBatch<double> b;
  make_training_batch(s, cfg, x0.data(), B, 1, ObjectiveMasks{}, rng, &b);
  int lo = 1000, hi = -1;
  double mean = 0;
  for (int t : b.t) lo = std::min(lo, t), hi = std::max(hi, t), mean += t;
  mean /= B;
  CHECK(lo == 1);
  CHECK(hi == 999);
  CHECK(mean == Approx(500).margin(5 * 288.4 / std::sqrt(double(B))));  // 5 SE
  // x_t statistics for x0 = 0: E[x_t] = 0, E[x_t²] = mean σ².
  double m2 = 0, expect = 0;
  for (size_t i = 0; i < B; ++i) m2 += b.x_t[i] * b.x_t[i], expect += std::pow(s.sigma(b.t[i]), 2);
  CHECK(m2 / B == Approx(expect / B).margin(5 * std::sqrt(2.0 / B)));
  // Same seed, same batch.
  SeededRandom r1(42), r2(42);
  ObjectiveBatch<double> b1, b2;
  make_training_batch(s, cfg, x0.data(), 64, 1, ObjectiveMasks{}, r1, &b1);
  make_training_batch(s, cfg, x0.data(), 64, 1, ObjectiveMasks{}, r2, &b2);
  CHECK(b1.t == b2.t);
  CHECK(b1.x_t == b2.x_t);
  cfg.t_min = 1000;
  CHECK_THROWS_AS(make_training_batch(s, cfg, x0.data(), 4, 1, ObjectiveMasks{}, r1, &b1),
                  InputError);
}

TEST_CASE("objective: t_power moves the draws to the low-noise levels; 1 is the uniform draw", "[objective]") {
  const Schedule s;
  const size_t B = 40000;
  std::vector<double> x0(B, 0.0);
  ObjectiveConfig cfg;
  // p = 1 draws exactly what uniform_index(T) draws from the same seed.
  SeededRandom r1(7), r2(7);
  ObjectiveBatch<double> b;
  make_training_batch(s, cfg, x0.data(), 256, 1, ObjectiveMasks{}, r1, &b);
  for (int t : b.t) REQUIRE(t == int(r2.uniform_index(1000)));
  // p = 2: t = ⌊1000 u²⌋, so P(t < 25) = √0.025 and E[t] ≈ 1000/3 − 1/2.
  cfg.t_power = 2.0;
  SeededRandom r3(11);
  make_training_batch(s, cfg, x0.data(), B, 1, ObjectiveMasks{}, r3, &b);
  double below = 0, mean = 0;
  int lo = 1000, hi = -1;
  for (int t : b.t) below += t < 25, mean += t, lo = std::min(lo, t), hi = std::max(hi, t);
  below /= B, mean /= B;
  CHECK(lo == 0);
  CHECK(hi <= 999);
  CHECK(hi >= 990);
  CHECK(below == Approx(std::sqrt(0.025)).margin(5 * std::sqrt(0.158 * 0.842 / B)));
  // Var(1000 u²) = 1000² · 4/45.
  CHECK(mean == Approx(1000.0 / 3 - 0.5).margin(5 * 1000 * std::sqrt(4.0 / 45 / B)));
  // With t_min the draws stay in [t_min, T).
  cfg.t_min = 500;
  make_training_batch(s, cfg, x0.data(), 2000, 1, ObjectiveMasks{}, r3, &b);
  for (int t : b.t) REQUIRE((t >= 500 && t < 1000));
  cfg.t_min = 0;
  cfg.t_power = 0.5;
  CHECK_THROWS_AS(make_training_batch(s, cfg, x0.data(), 4, 1, ObjectiveMasks{}, r3, &b), InputError);
}

namespace {
// A source whose uniform draw is always t (how train/latent_probe.cpp fixes the timestep).
struct AlwaysIndex final : RandomSource {
  explicit AlwaysIndex(uint64_t t) : t(t) {}
  void fill_normal(double* out, size_t n) override { std::fill(out, out + n, 0.0); }
  void fill_normal(float* out, size_t n) override { std::fill(out, out + n, 0.0f); }
  uint64_t uniform_index(uint64_t) override { return t; }
  uint64_t t;
};
}  // namespace

TEST_CASE("objective: fixed_time_objective makes a source that returns t draw t, whatever t_min and t_power",
          "[objective]") {
  const Schedule s;
  std::vector<double> x0(4, 0.0);
  ObjectiveBatch<double> b;
  ObjectiveConfig cfg;
  cfg.t_power = 2.0;
  cfg.t_min = 10;
  AlwaysIndex src(300);
  // The trap the probe fell into: with t_power 2 the index 300 of 2^30 is u ≈ 3e-7, so t = t_min.
  make_training_batch(s, cfg, x0.data(), 4, 1, ObjectiveMasks{}, src, &b);
  for (int t : b.t) CHECK(t == 10);
  make_training_batch(s, fixed_time_objective(cfg), x0.data(), 4, 1, ObjectiveMasks{}, src, &b);
  for (int t : b.t) CHECK(t == 300);
  const ObjectiveConfig f = fixed_time_objective(cfg);
  CHECK(f.prediction == cfg.prediction);
}
