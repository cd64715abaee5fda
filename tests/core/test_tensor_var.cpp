// Tensor views and storage, the caching pool, the autograd tape, RNG state.
#include <catch2/catch.hpp>

#include "core/allocator.h"
#include "core/error.h"
#include "core/ops/elementwise.h"
#include "core/ops/matmul.h"
#include "core/ops/reduce.h"
#include "core/rng.h"
#include "core/var.h"

using namespace caslayout;

TEST_CASE("tensor views share storage; clone copies", "[core]") {
  Tensor t = Tensor::from({2, 3}, {0, 1, 2, 3, 4, 5});
  Tensor v = t.view({3, 2});
  v[0] = 9;
  REQUIRE(t[0] == 9);
  Tensor r = t.rows(1, 2);
  REQUIRE(r.shape() == Shape({1, 3}));
  REQUIRE(r[0] == 3);
  Tensor c = t.clone();
  c[1] = -1;
  REQUIRE(t[1] == 1);
  REQUIRE(t.at({1, 2}) == 5);
  REQUIRE_THROWS_AS(t.view({4, 2}), InternalError);
  REQUIRE_THROWS_AS(Shape({1, 2, 3, 4}).push_back(5), InternalError);
}

TEST_CASE("the pool reuses freed blocks: a repeated step maps no fresh memory", "[core]") {
  auto step = [] {
    Var w(Tensor::full({64, 64}, 0.01f), true);
    Var x(Tensor::full({128, 64}, 1.f));
    Var y = sum_all(tanh(linear(x, w)));
    y.backward();
    return w.grad()[0];
  };
  step();
  step();
  PoolStats before = pool_stats();
  for (int i = 0; i < 5; ++i) step();
  PoolStats after = pool_stats();
  REQUIRE(after.fresh_allocs == before.fresh_allocs);
  REQUIRE(after.reused_allocs > before.reused_allocs);
}

TEST_CASE("backward accumulates over reuse and across calls; no-grad builds no graph", "[core]") {
  Var x(Tensor::from({1}, {3.f}), true);
  Var y = add(mul(x, x), x);  // y = x² + x, dy/dx = 2x + 1 = 7
  y.backward();
  REQUIRE(x.grad()[0] == Approx(7.f));
  Var y2 = scale(x, 2.f);
  y2.backward();
  REQUIRE(x.grad()[0] == Approx(9.f));  // accumulated
  x.zero_grad();
  REQUIRE(x.grad()[0] == 0.f);
  {
    NoGradGuard ng;
    Var z = mul(x, x);
    REQUIRE_FALSE(z.requires_grad());
    {
      EnableGradGuard eg;
      REQUIRE(mul(x, x).requires_grad());
    }
  }
  // A diamond: z = a·b with a = x+1, b = x·2 (x used on two paths).
  Var a = add_scalar(x, 1.f), b = scale(x, 2.f);
  Var z = mul(a, b);
  z.backward();
  REQUIRE(x.grad()[0] == Approx(2 * 3.f * 2 + 2.f));  // d(2x²+2x)/dx = 4x + 2 = 14
  REQUIRE_THROWS_AS(Var(Tensor::zeros({2}), true).backward(), InternalError);
}

TEST_CASE("rng is deterministic, restorable and splits into independent streams", "[core]") {
  Rng a(42), b(42);
  for (int i = 0; i < 10; ++i) REQUIRE(a.next_u64() == b.next_u64());
  a.normal();  // leaves a cached spare
  Rng::State s = a.state();
  float n1 = a.normal(), u1 = a.uniform();
  a.set_state(s);
  REQUIRE(a.normal() == n1);
  REQUIRE(a.uniform() == u1);
  Rng c = a.split(1), d = a.split(2);
  REQUIRE(c.next_u64() != d.next_u64());
  double m = 0, v = 0;
  Rng e(7);
  for (int i = 0; i < 20000; ++i) {
    double x = e.normal_double();
    m += x;
    v += x * x;
  }
  REQUIRE(std::fabs(m / 20000) < 0.03);
  REQUIRE(std::fabs(v / 20000 - 1) < 0.05);
}
