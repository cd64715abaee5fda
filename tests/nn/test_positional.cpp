// Sinusoidal codes: layout (cos half first), frequencies, the fixed slot period,
// and the timestep MLP's shape.
#include <catch2/catch.hpp>
#include <cmath>

#include "nn/positional.h"
#include "nn_test_util.h"

using namespace caslayout;
using namespace caslayout::nn;

TEST_CASE("timestep embedding: cos half first, period 1e4", "[nn]") {
  Tensor t = Tensor::from({3}, {0.f, 1.f, 500.f});
  Tensor e = timestep_embedding(t, 8);
  REQUIRE(e.shape() == Shape({3, 8}));
  for (int k = 0; k < 4; ++k) {
    CHECK(e.at({0, k}) == 1.f);      // cos(0)
    CHECK(e.at({0, 4 + k}) == 0.f);  // sin(0)
    const double f = std::pow(1e4, -k / 4.0);
    CHECK(e.at({2, k}) == Approx(std::cos(500.0 * f)).margin(1e-6));
    CHECK(e.at({2, 4 + k}) == Approx(std::sin(500.0 * f)).margin(1e-6));
  }
  CHECK(e.at({1, 0}) == Approx(std::cos(1.0)));  // f_0 = 1
  CHECK_THROWS_AS(timestep_embedding(t, 7), InternalError);
}

TEST_CASE("slot positional code uses the given fixed period", "[nn]") {
  Tensor pe = slot_positional_code(12, 6, 12.0);
  REQUIRE(pe.shape() == Shape({12, 6}));
  // f_k = 12^(−k/3): the lowest frequency's period is 12^(2/3)·2π slots.
  for (int i = 0; i < 12; ++i)
    for (int k = 0; k < 3; ++k) {
      const double f = std::pow(12.0, -k / 3.0);
      CHECK(pe.at({i, k}) == Approx(std::cos(i * f)).margin(1e-6));
      CHECK(pe.at({i, 3 + k}) == Approx(std::sin(i * f)).margin(1e-6));
    }
  // The code of a slot does not depend on how many slots are requested.
  Tensor more = slot_positional_code(20, 6, 12.0);
  for (int64_t j = 0; j < pe.numel(); ++j) CHECK(more[j] == pe[j]);
}

TEST_CASE("harmonic slot code: n-periodic harmonics, slots about equally far apart", "[nn]") {
  auto dist = [](const Tensor& c, int64_t i, int64_t j) {
    const int64_t w = c.size(1);
    double s = 0;
    for (int64_t k = 0; k < w; ++k) s += std::pow(double(c[i * w + k]) - double(c[j * w + k]), 2);
    return std::sqrt(s);
  };
  auto spread = [&](const Tensor& c) {  // min / max distance over distinct slot pairs
    double lo = 1e30, hi = 0;
    for (int64_t i = 0; i < c.size(0); ++i)
      for (int64_t j = i + 1; j < c.size(0); ++j) lo = std::min(lo, dist(c, i, j)), hi = std::max(hi, dist(c, i, j));
    return lo / hi;
  };
  const Tensor h = harmonic_slot_code(24, 32);
  REQUIRE(h.shape() == Shape({24, 32}));
  for (int64_t i : {0, 5, 23})
    for (int k = 0; k < 16; ++k) {
      const double a = 2.0 * M_PI * double(k + 1) * double(i) / 24.0;
      CHECK(h.at({i, k}) == Approx(std::cos(a)).margin(1e-6));
      CHECK(h.at({i, 16 + k}) == Approx(std::sin(a)).margin(1e-6));
    }
  // 16 harmonics of 24 slots: every pair of slots is at least 0.85 of the largest
  // distance apart; the geometric code (the VAE's default) puts slots 0 and 1 far
  // closer than its farthest pair.
  CHECK(spread(h) > 0.85);
  CHECK(spread(slot_positional_code(24, 32, 24.0)) < 0.3);
  // width/2 >= n - 1: exactly equidistant.
  CHECK(spread(harmonic_slot_code(9, 16)) == Approx(1.0).epsilon(1e-5));
  CHECK_THROWS_AS(harmonic_slot_code(24, 7), InternalError);
}

TEST_CASE("TimestepEmbedding: sinusoid -> Linear -> GELU -> Linear", "[nn]") {
  Rng rng(3);
  TimestepEmbedding te(128, 128, 128, rng);
  CHECK(te.num_parameters() == 2 * (128 * 128 + 128));  // docs/design/cascade.md §10.1: time MLP 33,024
  Var y = te.forward(Tensor::from({2}, {3.f, 999.f}));
  CHECK(y.shape() == Shape({2, 128}));
  CHECK(y.requires_grad());
}
