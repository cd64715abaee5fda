// Finite-difference gradient tests of the elementwise ops, including broadcasting.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/error.h"
#include "core/grad_check.h"
#include "core/ops/elementwise.h"
#include "tests/core/op_test_util.h"

using namespace caslayout;
using namespace caslayout::test;

TEST_CASE("binary ops: gradients, same shape and broadcast", "[grad]") {
  using F = Var (*)(const Var&, const Var&);
  std::vector<std::pair<const char*, F>> ops = {{"add", add}, {"sub", sub}, {"mul", mul}};
  std::vector<std::pair<Shape, Shape>> shapes = {
      {{3, 4}, {3, 4}}, {{2, 3, 4}, {4}}, {{2, 3, 4}, {2, 1, 4}}, {{2, 1, 4}, {1, 3, 1}}, {{5}, {1}}};
  for (auto& [name, op] : ops)
    for (auto& [sa, sb] : shapes) {
      INFO(name << " " << sa.str() << " " << sb.str());
      check(name, [op = op](std::vector<Var>& v) { return op(v[0], v[1]); }, {rv(sa, 1), rv(sb, 2)});
    }
  // div: keep the denominator away from 0.
  check("div", [](std::vector<Var>& v) { return div(v[0], v[1]); }, {rv({2, 3, 4}, 3), rv({3, 1}, 4, 0.5f, 2.f)});
}

TEST_CASE("broadcast shapes are checked, never fixed up", "[core]") {
  Var a(Tensor::zeros({2, 3})), b(Tensor::zeros({2, 4}));
  REQUIRE_THROWS_AS(add(a, b), InternalError);
  REQUIRE(broadcast_shape({2, 1, 4}, {3, 1}, "t") == Shape({2, 3, 4}));
}

TEST_CASE("unary ops: gradients", "[grad]") {
  using F = Var (*)(const Var&);
  std::vector<std::pair<const char*, F>> smooth = {{"exp", exp},   {"tanh", tanh}, {"sigmoid", sigmoid},
                                                   {"gelu", gelu}, {"silu", silu}, {"square", square},
                                                   {"neg", neg}};
  for (auto& [name, op] : smooth)
    check(name, [op = op](std::vector<Var>& v) { return op(v[0]); }, {rv({3, 5}, 7, -2.f, 2.f)});
  check("log", [](std::vector<Var>& v) { return log(v[0]); }, {rv({3, 5}, 8, 0.5f, 3.f)});
  check("sqrt", [](std::vector<Var>& v) { return sqrt(v[0]); }, {rv({3, 5}, 9, 0.5f, 3.f)});
  // relu: inputs kept off the kink at 0.
  Rng r(10);
  Tensor t = random_tensor({4, 6}, r, 0.1f, 1.f);
  for (int64_t i = 0; i < t.numel(); i += 2) t[i] = -t[i];
  check("relu", [](std::vector<Var>& v) { return relu(v[0]); }, {Var(t)});
  check("scale", [](std::vector<Var>& v) { return scale(v[0], -2.5f); }, {rv({7}, 11)});
  check("add_scalar", [](std::vector<Var>& v) { return add_scalar(v[0], 3.f); }, {rv({7}, 12)});
}

TEST_CASE("gelu matches the erf form; silu and sigmoid values", "[core]") {
  Var x(Tensor::from({3}, {-1.f, 0.f, 2.f}));
  Tensor g = gelu(x).value();
  for (int i = 0; i < 3; ++i) {
    float v = x.value()[i];
    REQUIRE(g[i] == Approx(0.5 * v * (1 + std::erf(v / std::sqrt(2.0)))).margin(1e-6));
  }
  REQUIRE(sigmoid(x).value()[1] == Approx(0.5f));
  REQUIRE(silu(x).value()[2] == Approx(2.0 / (1 + std::exp(-2.0))));
}

TEST_CASE("broadcast_to and sum_to are adjoint and differentiable", "[grad]") {
  check("broadcast_to", [](std::vector<Var>& v) { return broadcast_to(v[0], {2, 3, 4}); }, {rv({3, 1}, 13)});
  check("sum_to", [](std::vector<Var>& v) { return sum_to(v[0], {3, 1}); }, {rv({2, 3, 4}, 14)});
  Var x(Tensor::from({2, 1}, {1.f, 2.f}));
  Tensor b = broadcast_to(x, {2, 3}).value();
  REQUIRE(b.to_vector() == std::vector<float>{1, 1, 1, 2, 2, 2});
  Tensor s = sum_to(Var(b), {2, 1}).value();
  REQUIRE(s.to_vector() == std::vector<float>{3, 6});
  REQUIRE_THROWS_AS(sum_to(Var(b), {3, 1}), InternalError);
}
