// softmax / log_softmax over the last dim with masks: FD gradients, rows sum to
// 1, masked entries exactly 0, all-masked rows 0 (not NaN), stability.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/error.h"
#include "core/grad_check.h"
#include "core/parallel.h"
#include "core/ops/softmax.h"
#include "tests/core/op_test_util.h"

using namespace caslayout;
using namespace caslayout::test;

namespace {

}  // namespace

TEST_CASE("softmax and log_softmax: finite-difference gradients, with and without mask", "[grad]") {
  // Row 2 fully masked, row 0 keeps a single entry.
  const Tensor mask = mask_of({2, 2, 5}, "00100 11011 00000 10101");
  check("softmax", [](std::vector<Var>& v) { return softmax(v[0]); }, {rv({3, 7}, 1, -2.f, 2.f)});
  check("softmax masked", [&](std::vector<Var>& v) { return softmax(v[0], mask); }, {rv({2, 2, 5}, 2, -2.f, 2.f)});
  check("log_softmax", [](std::vector<Var>& v) { return log_softmax(v[0]); }, {rv({3, 7}, 3, -2.f, 2.f)});
  check("log_softmax masked", [&](std::vector<Var>& v) { return log_softmax(v[0], mask); },
        {rv({2, 2, 5}, 4, -2.f, 2.f)});
}

// The threaded row loop is checked against one thread (bit-exact: rows are
// independent), not by finite differences, whose thousands of threaded forwards
// crawl on a loaded 2-core machine.
TEST_CASE("softmax and log_softmax: threaded rows equal the serial result", "[core]") {
  Rng r(5);
  Tensor mask(Shape{64, 300});
  for (int64_t i = 0; i < mask.numel(); ++i) mask[i] = r.bernoulli(0.8) ? 1.f : 0.f;
  Tensor seed = random_tensor({64, 300}, r);
  for (bool log_form : {false, true}) {
    std::vector<std::vector<float>> out, grad;
    const int threads = num_threads();
    for (int t : {1, threads}) {
      set_num_threads(t);
      Var x = rv({64, 300}, 6, -2.f, 2.f);
      x.set_requires_grad(true);
      Var y = log_form ? log_softmax(x, mask) : softmax(x, mask);
      y.backward(seed);
      out.push_back(y.value().to_vector());
      grad.push_back(x.grad().to_vector());
    }
    set_num_threads(threads);
    CHECK(out[0] == out[1]);
    CHECK(grad[0] == grad[1]);
  }
}

TEST_CASE("softmax rows sum to 1; masked entries are exactly 0; all-masked rows are 0", "[core]") {
  const Tensor mask = mask_of({4, 6}, "111111 010010 000000 100000");
  Var x = rv({4, 6}, 11, -5.f, 5.f);
  x.value()[1 * 6 + 0] = 1e4f;  // a masked entry far above the rest must not matter
  Tensor p = softmax(x, mask).value();
  Tensor lp = log_softmax(x, mask).value();
  for (int64_t r = 0; r < 4; ++r) {
    double sum = 0;
    for (int64_t j = 0; j < 6; ++j) {
      const float m = mask[r * 6 + j], pv = p[r * 6 + j];
      REQUIRE(std::isfinite(pv));
      REQUIRE(std::isfinite(lp[r * 6 + j]));
      if (m == 0.f) {
        CHECK(pv == 0.f);
        CHECK(lp[r * 6 + j] == 0.f);
      } else {
        CHECK(std::exp(lp[r * 6 + j]) == Approx(pv).epsilon(1e-5));
      }
      sum += pv;
    }
    CHECK(sum == Approx(r == 2 ? 0.0 : 1.0).margin(1e-6));
  }
  CHECK(p[3 * 6 + 0] == 1.f);  // a single kept entry takes all the mass

  // Unmasked rows sum to 1 too, and huge logits do not overflow.
  Var big = rv({3, 9}, 12, 500.f, 900.f);
  Tensor pb = softmax(big).value();
  for (int64_t r = 0; r < 3; ++r) {
    double s = 0;
    for (int64_t j = 0; j < 9; ++j) s += pb[r * 9 + j];
    CHECK(s == Approx(1.0).margin(1e-5));
  }
}

TEST_CASE("all-masked softmax rows give zero, finite gradients", "[core]") {
  const Tensor mask = mask_of({2, 3}, "000 110");
  Var x = rv({2, 3}, 21, -2.f, 2.f);
  x.set_requires_grad(true);
  Rng r(22);
  softmax(x, mask).backward(random_tensor({2, 3}, r));
  for (int64_t j = 0; j < 3; ++j) CHECK(x.grad()[j] == 0.f);
  CHECK(x.grad()[5] == 0.f);
  x.clear_grad();
  log_softmax(x, mask).backward(random_tensor({2, 3}, r));
  for (int64_t j = 0; j < 3; ++j) CHECK(x.grad()[j] == 0.f);
  for (int64_t i = 0; i < 6; ++i) REQUIRE(std::isfinite(x.grad()[i]));
}

TEST_CASE("softmax rejects a mask of the wrong shape", "[core]") {
  REQUIRE_THROWS_AS(softmax(rv({2, 3}, 31, -2.f, 2.f), Tensor::zeros({3, 2})), InternalError);
  REQUIRE_THROWS_AS(log_softmax(rv({2, 3}, 32, -2.f, 2.f), Tensor::zeros({6})), InternalError);
}
