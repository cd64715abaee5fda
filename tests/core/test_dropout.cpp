// dropout: identity in eval mode and at p = 0, keep rate and scaling in
// training, seeded reproducibility, and gradients through a fixed mask.
#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/grad_check.h"
#include "core/ops/dropout.h"

using namespace caslayout;

TEST_CASE("dropout is the identity when not training or p = 0", "[core]") {
  Rng r(1);
  Var x(random_tensor({4, 5}, r), true);
  Rng d(2);
  const Rng::State before = d.state();
  CHECK(dropout(x, 0.5f, false, d).node() == x.node());
  CHECK(dropout(x, 0.f, true, d).node() == x.node());
  CHECK(d.state() == before);  // no draws
  REQUIRE_THROWS_AS(dropout(x, 1.f, true, d), InternalError);
  REQUIRE_THROWS_AS(dropout(x, -0.1f, true, d), InternalError);
}

TEST_CASE("dropout keeps about 1 - p of the entries, scaled by 1/(1 - p)", "[core]") {
  const float p = 0.3f;
  Var x(Tensor::full({100, 100}, 2.f));
  Rng d(3);
  Tensor y = dropout(x, p, true, d).value();
  int64_t kept = 0;
  for (int64_t i = 0; i < y.numel(); ++i) {
    if (y[i] != 0.f) {
      ++kept;
      REQUIRE(y[i] == Approx(2.f / (1.f - p)));
    }
  }
  const double rate = double(kept) / y.numel();
  CHECK(rate == Approx(1.0 - p).margin(0.02));  // 10^4 draws: sd ≈ 0.005
  // The same seed draws the same mask; another seed a different one.
  Rng a(7), b(7), c(8);
  CHECK(dropout(x, p, true, a).value().to_vector() == dropout(x, p, true, b).value().to_vector());
  CHECK(dropout(x, p, true, a).value().to_vector() != dropout(x, p, true, c).value().to_vector());
}

TEST_CASE("dropout: finite-difference gradient through a fixed mask", "[grad]") {
  Rng r(11);
  auto rep = grad_check(
      "dropout",
      [](std::vector<Var>& v) {
        Rng d(12);  // reseeded per call: the finite differences see the same mask
        return dropout(v[0], 0.4f, true, d);
      },
      {Var(random_tensor({6, 7}, r))});
  INFO(rep.text);
  REQUIRE(rep.ok);
}
