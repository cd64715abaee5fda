// Tensor views and storage, the caching pool, the autograd tape, RNG state.
#include <catch2/catch.hpp>

#include "core/allocator.h"
#include "core/error.h"
#include "core/ops/elementwise.h"
#include "core/ops/matmul.h"
#include "core/ops/reduce.h"
#include "core/parallel.h"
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

TEST_CASE("first gradient writes assign, later ones add; a shared input gets both", "[core]") {
  // add(x, x) and a chain through linear + layer-norm-free ops: the fresh
  // (uninitialised) buffer path must equal the accumulate path.
  Var x(Tensor::from({2, 3}, {0.5f, -1.f, 2.f, 0.25f, 1.5f, -0.75f}), true);
  Var w(Tensor::from({3, 3}, {1, 2, 0, -1, 0.5f, 1, 0, 1, -2}), true);
  Var y = sum_all(gelu(add(linear(x, w), linear(x, w))));
  y.backward();
  Tensor g1 = x.grad().clone();
  x.zero_grad();
  w.zero_grad();
  Var y2 = sum_all(gelu(scale(linear(x, w), 2.f)));
  y2.backward();
  for (int64_t i = 0; i < 6; ++i) REQUIRE(g1[i] == Approx(x.grad()[i]).epsilon(1e-6));
  // GradInputs::grad_for_write reports a fresh buffer only once.
  Var a(Tensor::full({4}, 1.f), true);
  Var b = add(a, a);
  b.backward(Tensor::full({4}, 2.f));
  for (int64_t i = 0; i < 4; ++i) REQUIRE(a.grad()[i] == 4.f);
}

TEST_CASE("SerialRegion makes parallel loops and GEMMs serial on this thread, and nests", "[core]") {
  const int before = num_threads();
  {
    SerialRegion outer;
    REQUIRE(num_threads() == 1);
    {
      SerialRegion inner(false);  // disabled inside an enabled one: still serial
      REQUIRE(num_threads() == 1);
    }
    REQUIRE(num_threads() == 1);
  }
  REQUIRE(num_threads() == before);
  SerialRegion off(false);
  REQUIRE(num_threads() == before);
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
