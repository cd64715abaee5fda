// The seeded normal source: distribution (moments, tails beyond the ziggurat's base
// layer, KS distance), bulk/scalar paths, determinism and uniform integers.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "diffusion/sampler_random.h"

using namespace caslayout::diffusion;

namespace {
double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }
}  // namespace

TEST_CASE("SeededRandom normals: moments, tails and KS distance", "[sampler][random]") {
  SeededRandom rng(123);
  const size_t n = 2000000;
  std::vector<double> x(n);
  rng.fill_normal(x.data(), n);  // bulk path
  double m1 = 0, m2 = 0, m4 = 0;
  size_t beyond2 = 0, beyond_r = 0;
  for (double v : x) {
    m1 += v, m2 += v * v, m4 += v * v * v * v;
    beyond2 += std::fabs(v) > 2;
    beyond_r += std::fabs(v) > 3.7;  // beyond the base layer r = 3.654: the tail path
  }
  m1 /= n, m2 /= n, m4 /= n;
  CHECK(std::fabs(m1) < 5 / std::sqrt(double(n)));
  CHECK(std::fabs(m2 - 1) < 5 * std::sqrt(2.0 / n));
  CHECK(std::fabs(m4 - 3) < 5 * std::sqrt(96.0 / n));
  const double p2 = 2 * normal_cdf(-2), pr = 2 * normal_cdf(-3.7);
  CHECK(std::fabs(double(beyond2) - n * p2) < 5 * std::sqrt(n * p2));
  CHECK(std::fabs(double(beyond_r) - n * pr) < 5 * std::sqrt(n * pr));
  // Kolmogorov-Smirnov on a subsample of the scalar path.
  std::vector<double> y(100000);
  for (double& v : y) v = rng.normal();
  std::sort(y.begin(), y.end());
  double d = 0;
  for (size_t i = 0; i < y.size(); ++i) {
    const double f = normal_cdf(y[i]);
    d = std::max({d, std::fabs(f - double(i) / y.size()), std::fabs(f - double(i + 1) / y.size())});
  }
  CHECK(d < 1.95 / std::sqrt(double(y.size())));  // 0.1 % level
}

TEST_CASE("SeededRandom: same seed and calls => same values", "[sampler][random]") {
  SeededRandom a(7), b(7), c(8);
  std::vector<double> da(1000), db(1000), dc(1000);
  a.fill_normal(da.data(), 1000);
  b.fill_normal(db.data(), 1000);
  c.fill_normal(dc.data(), 1000);
  CHECK(da == db);
  CHECK(da != dc);
  SeededRandom f(7), g(7);
  std::vector<float> fa(1000), fb(1000);
  f.fill_normal(fa.data(), 1000);
  g.fill_normal(fb.data(), 1000);
  CHECK(fa == fb);
  // Small fills use the scalar stream; the stream stays deterministic.
  SeededRandom s1(9), s2(9);
  double u[3], v[3];
  s1.fill_normal(u, 3);
  s2.fill_normal(v, 3);
  CHECK(std::equal(u, u + 3, v));
}

TEST_CASE("SeededRandom uniform_index is uniform and in range", "[sampler][random]") {
  SeededRandom rng(1);
  const int k = 7;
  const int n = 70000;
  std::vector<int> counts(k, 0);
  for (int i = 0; i < n; ++i) {
    const uint64_t v = rng.uniform_index(k);
    REQUIRE(v < uint64_t(k));
    ++counts[v];
  }
  double chi2 = 0;
  for (int c : counts) chi2 += std::pow(c - n / double(k), 2) / (n / double(k));
  CHECK(chi2 < 22.5);  // chi-square, 6 dof, p = 0.001
  for (int i = 0; i < 100; ++i) CHECK(rng.uniform_index(1) == 0);
}

TEST_CASE("SeededRandom float fills (two normals per draw): moments and tails",
          "[sampler][random]") {
  SeededRandom rng(321);
  const size_t n = 2000000;
  std::vector<float> x(n);
  rng.fill_normal(x.data(), n);
  double m1 = 0, m2 = 0, m4 = 0;
  size_t beyond2 = 0, beyond_r = 0;
  for (float f : x) {
    const double v = f;
    m1 += v, m2 += v * v, m4 += v * v * v * v;
    beyond2 += std::fabs(v) > 2;
    beyond_r += std::fabs(v) > 3.7;
  }
  m1 /= n, m2 /= n, m4 /= n;
  CHECK(std::fabs(m1) < 5 / std::sqrt(double(n)));
  CHECK(std::fabs(m2 - 1) < 5 * std::sqrt(2.0 / n));
  CHECK(std::fabs(m4 - 3) < 5 * std::sqrt(96.0 / n));
  const double p2 = 2 * normal_cdf(-2), pr = 2 * normal_cdf(-3.7);
  CHECK(std::fabs(double(beyond2) - n * p2) < 5 * std::sqrt(n * p2));
  CHECK(std::fabs(double(beyond_r) - n * pr) < 5 * std::sqrt(n * pr));
  // Neighbouring values come from the two halves of one draw: they must be uncorrelated.
  double c = 0;
  for (size_t i = 0; i + 1 < n; i += 2) c += double(x[i]) * double(x[i + 1]);
  CHECK(std::fabs(c / (n / 2)) < 5 / std::sqrt(n / 2.0));
}
