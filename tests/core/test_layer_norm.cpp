// layer_norm: FD gradients with and without affine; fused equals the
// composition of primitive ops (forward and gradients); normalised statistics.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/error.h"
#include "core/grad_check.h"
#include "core/ops/elementwise.h"
#include "core/ops/layer_norm.h"
#include "core/ops/reduce.h"
#include "tests/core/op_test_util.h"

using namespace caslayout;
using namespace caslayout::test;

namespace {

// Reference from primitive ops: (x − mean) / sqrt(var + eps) · gamma + beta.
Var composed_layer_norm(const Var& x, const Var& gamma, const Var& beta, float eps) {
  Var xc = sub(x, mean(x, -1, true));
  Var var = mean(square(xc), -1, true);
  Var y = div(xc, sqrt(add_scalar(var, eps)));
  if (gamma.defined()) y = mul(y, gamma);
  if (beta.defined()) y = add(y, beta);
  return y;
}

}  // namespace

TEST_CASE("layer_norm: finite-difference gradients with and without affine", "[grad]") {
  check("layer_norm affine", [](std::vector<Var>& v) { return layer_norm(v[0], v[1], v[2]); },
        {rv({2, 3, 6}, 1, -2.f, 2.f), rv({6}, 2, 0.5f, 1.5f), rv({6}, 3)});
  check("layer_norm plain", [](std::vector<Var>& v) { return layer_norm(v[0]); }, {rv({4, 5}, 4, -2.f, 2.f)});
  check("layer_norm gamma only", [](std::vector<Var>& v) { return layer_norm(v[0], v[1]); },
        {rv({3, 4}, 5, -2.f, 2.f), rv({4}, 6, 0.5f, 1.5f)});
  check("layer_norm beta only", [](std::vector<Var>& v) { return layer_norm(v[0], Var(), v[1]); },
        {rv({3, 4}, 7, -2.f, 2.f), rv({4}, 8)});
}

TEST_CASE("layer_norm equals its composition from primitive ops", "[core]") {
  const float eps = 1e-5f;
  // The second shape has enough rows for the threaded row loop and the
  // column-split parameter gradients (too many outputs for a clean FD check).
  for (int variant = 0; variant < 3; ++variant) {
    const bool affine = variant != 1;
    const Shape shape = variant == 2 ? Shape{300, 64} : Shape{5, 7, 16};
    const int64_t c = shape.back();
    Var x = rv(shape, 21, -3.f, 3.f), g = rv({c}, 22, 0.5f, 1.5f), b = rv({c}, 23);
    for (Var* v : {&x, &g, &b}) v->set_requires_grad(true);
    Rng r(24);
    Tensor seed = random_tensor(x.shape(), r);
    Var fused = affine ? layer_norm(x, g, b, eps) : layer_norm(x, Var(), Var(), eps);
    fused.backward(seed);
    Tensor gx = x.grad().clone();
    Tensor gg = affine ? g.grad().clone() : Tensor();
    Tensor gb = affine ? b.grad().clone() : Tensor();
    x.clear_grad();
    g.clear_grad();
    b.clear_grad();
    Var ref = affine ? composed_layer_norm(x, g, b, eps) : composed_layer_norm(x, Var(), Var(), eps);
    ref.backward(seed);
    INFO("affine " << affine << " shape " << shape.str());
    CHECK(max_rel_diff(fused.value(), ref.value()) < 1e-5);
    CHECK(max_rel_diff(gx, x.grad()) < 1e-5);
    if (affine) {
      CHECK(max_rel_diff(gg, g.grad()) < 1e-5);
      CHECK(max_rel_diff(gb, b.grad()) < 1e-5);
    }
  }
}

// With an offset of 1000 a float mean is off by ~1e-4 relative to the spread;
// the corrected two-pass kernel brings the normalised mean well below that.
TEST_CASE("layer_norm rows have mean 0 and variance 1, even with a large offset", "[core]") {
  Var x = rv({3, 32}, 31, 1000.f, 1002.f);
  Tensor y = layer_norm(x).value();
  for (int64_t r = 0; r < 3; ++r) {
    double m = 0, v = 0;
    for (int64_t j = 0; j < 32; ++j) m += y[r * 32 + j];
    m /= 32;
    for (int64_t j = 0; j < 32; ++j) v += (y[r * 32 + j] - m) * (y[r * 32 + j] - m);
    v /= 32;
    CHECK(m == Approx(0.0).margin(1e-4));
    CHECK(v == Approx(1.0).epsilon(1e-3));
  }
}

TEST_CASE("layer_norm rejects parameters of the wrong size", "[core]") {
  REQUIRE_THROWS_AS(layer_norm(rv({2, 4}, 41), rv({3}, 42)), InternalError);
  REQUIRE_THROWS_AS(layer_norm(rv({2, 4}, 43), Var(), rv({4, 1}, 44)), InternalError);
}
