// Losses: values against direct sums, FD gradients, masks (per element and per
// row), cross-entropy ignore index, class weights and row mask, and the fused
// cross-entropy against log_softmax + gather.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/error.h"
#include "core/grad_check.h"
#include "core/parallel.h"
#include "core/ops/elementwise.h"
#include "core/ops/loss.h"
#include "core/ops/reduce.h"
#include "core/ops/shape_ops.h"
#include "core/ops/softmax.h"
#include "tests/core/op_test_util.h"

using namespace caslayout;
using namespace caslayout::test;

namespace {

float scalar(const Var& v) { return v.value()[0]; }

}  // namespace

TEST_CASE("masked_mse: value, per-element and per-row masks, gradients", "[grad]") {
  Var p = rv({2, 3, 4}, 1), t = rv({2, 3, 4}, 2);
  const Tensor rows = mask_of({2, 3}, "101 011");
  const Tensor rows1 = rows.view({2, 3, 1});
  Rng r(3);
  Tensor elems(Shape{2, 3, 4});
  for (int64_t i = 0; i < elems.numel(); ++i) elems[i] = r.bernoulli(0.6) ? 1.f : 0.f;

  // Σ over valid slots of the per-slot squared error, / number of valid slots.
  double want = 0;
  for (int64_t i = 0; i < 24; ++i)
    if (rows[i / 4] != 0.f) want += std::pow(double(p.value()[i]) - t.value()[i], 2);
  want /= 4.0;
  CHECK(scalar(masked_mse(p, t, rows, 4.f)) == Approx(want).epsilon(1e-6));
  CHECK(scalar(masked_mse(p, t, rows1, 4.f)) == Approx(want).epsilon(1e-6));
  double all = 0, some = 0;
  for (int64_t i = 0; i < 24; ++i) {
    const double d2 = std::pow(double(p.value()[i]) - t.value()[i], 2);
    all += d2;
    some += elems[i] * d2;
  }
  CHECK(scalar(masked_mse(p, t, Tensor(), 24.f)) == Approx(all / 24).epsilon(1e-6));
  CHECK(scalar(masked_mse(p, t, elems, 2.f)) == Approx(some / 2).epsilon(1e-6));

  check("masked_mse rows", [&](std::vector<Var>& v) { return masked_mse(v[0], v[1], rows, 3.f); },
        {rv({2, 3, 4}, 4), rv({2, 3, 4}, 5)});
  check("masked_mse elems", [&](std::vector<Var>& v) { return masked_mse(v[0], v[1], elems, 7.f); },
        {rv({2, 3, 4}, 6), rv({2, 3, 4}, 7)});
  REQUIRE_THROWS_AS(masked_mse(p, t, Tensor::zeros({3, 2}), 1.f), InternalError);
  REQUIRE_THROWS_AS(masked_mse(p, t, rows, 0.f), InternalError);
}

TEST_CASE("cross_entropy: value, ignore index, class weights, row mask, gradients", "[grad]") {
  const int64_t rows = 6, k = 4;
  Var logits = rv({rows, k}, 11, -3.f, 3.f);
  IndexTensor tg({rows}, {2, -100, 0, 3, 3, 1});
  const Tensor w = Tensor::from({k}, std::vector<float>{0.5f, 2.f, 1.f, 3.f});

  auto reference = [&](const Tensor* weights, const Tensor* row_mask) {
    double num = 0, den = 0;
    for (int64_t r = 0; r < rows; ++r) {
      if (tg[r] == -100 || (row_mask && (*row_mask)[r] == 0.f)) continue;
      double mx = -1e30, s = 0;
      for (int64_t j = 0; j < k; ++j) mx = std::max(mx, double(logits.value()[r * k + j]));
      for (int64_t j = 0; j < k; ++j) s += std::exp(logits.value()[r * k + j] - mx);
      const double wr = weights ? (*weights)[tg[r]] : 1.0;
      num += wr * (mx + std::log(s) - logits.value()[r * k + tg[r]]);
      den += wr;
    }
    return num / den;
  };
  CrossEntropyOptions plain;
  CHECK(scalar(cross_entropy(logits, tg, plain)) == Approx(reference(nullptr, nullptr)).epsilon(1e-5));
  CrossEntropyOptions weighted;
  weighted.class_weights = w;
  CHECK(scalar(cross_entropy(logits, tg, weighted)) == Approx(reference(&w, nullptr)).epsilon(1e-5));
  CrossEntropyOptions masked = weighted;
  masked.row_mask = mask_of({rows}, "110101");
  CHECK(scalar(cross_entropy(logits, tg, masked)) ==
        Approx(reference(&w, &masked.row_mask)).epsilon(1e-5));
  // A different ignore index: -100 is now an error, 3 is skipped.
  CrossEntropyOptions ign3;
  ign3.ignore_index = 3;
  REQUIRE_THROWS_AS(cross_entropy(logits, tg, ign3), InternalError);

  for (const CrossEntropyOptions* o : {&plain, &weighted, &masked})
    check("cross_entropy", [&](std::vector<Var>& v) { return cross_entropy(v[0], tg, *o); },
          {rv({rows, k}, 12, -3.f, 3.f)});
  // (..., K) logits are rows too.
  IndexTensor tg3({2, 3}, {0, 1, 2, 3, -100, 1});
  check("cross_entropy 3-D", [&](std::vector<Var>& v) { return cross_entropy(v[0], tg3, weighted); },
        {rv({2, 3, k}, 13, -3.f, 3.f)});
}

TEST_CASE("cross_entropy with every row ignored is 0 with zero gradient", "[core]") {
  Var logits = rv({3, 5}, 21);
  logits.set_requires_grad(true);
  Var loss = cross_entropy(logits, IndexTensor::full({3}, -100));
  REQUIRE(scalar(loss) == 0.f);
  loss.backward();
  for (int64_t i = 0; i < 15; ++i) CHECK(logits.grad()[i] == 0.f);
}

TEST_CASE("fused cross_entropy equals log_softmax + gather, forward and gradient", "[core]") {
  const int64_t rows = 7, k = 5;
  IndexTensor tg({rows}, {4, 0, -100, 2, 2, 1, 3});
  const Tensor w = Tensor::from({k}, std::vector<float>{1.f, 0.25f, 2.f, 1.5f, 0.5f});
  Var a = rv({rows, k}, 31, -4.f, 4.f);
  a.set_requires_grad(true);
  Var b(a.value().clone(), true);

  CrossEntropyOptions opt;
  opt.class_weights = w;
  Var fused = cross_entropy(a, tg, opt);
  fused.backward();

  // Composed: -Σ w_t · log_softmax[t] / Σ w_t, ignored rows weighted 0.
  IndexTensor safe({rows, 1}, std::vector<int32_t>(tg.data));
  Tensor rw(Shape{rows, 1});
  double wsum = 0;
  for (int64_t r = 0; r < rows; ++r) {
    const bool keep = tg[r] != -100;
    safe[r] = keep ? tg[r] : 0;
    rw[r] = keep ? w[tg[r]] : 0.f;
    wsum += rw[r];
  }
  Var picked = gather(log_softmax(b), 1, safe);
  Var ref = scale(sum_all(mul(picked, Var(rw))), static_cast<float>(-1.0 / wsum));
  ref.backward();
  CHECK(max_rel_diff(fused.value(), ref.value()) < 1e-5);
  CHECK(max_rel_diff(a.grad(), b.grad()) < 1e-5);
}

TEST_CASE("kl_normal: value, mask, gradients", "[grad]") {
  Var mu = rv({2, 3, 4}, 41), lv = rv({2, 3, 4}, 42, -1.5f, 1.f);
  const Tensor rows = mask_of({2, 3}, "110 001");
  double want = 0;
  for (int64_t i = 0; i < 24; ++i)
    if (rows[i / 4] != 0.f) {
      const double m = mu.value()[i], l = lv.value()[i];
      want += 0.5 * (m * m + std::exp(l) - 1 - l);
    }
  CHECK(scalar(kl_normal(mu, lv, rows, 3.f)) == Approx(want / 3).epsilon(1e-5));
  // KL of the prior to itself is 0.
  CHECK(scalar(kl_normal(Var(Tensor::zeros({4, 2})), Var(Tensor::zeros({4, 2})), Tensor(), 1.f)) == 0.f);
  check("kl_normal", [&](std::vector<Var>& v) { return kl_normal(v[0], v[1], rows, 3.f); },
        {rv({2, 3, 4}, 43), rv({2, 3, 4}, 44, -1.5f, 1.f)});
  check("kl_normal unmasked", [](std::vector<Var>& v) { return kl_normal(v[0], v[1], Tensor(), 10.f); },
        {rv({5, 2}, 45), rv({5, 2}, 46, -1.5f, 1.f)});
}

TEST_CASE("cross_entropy over many rows is the same on one thread and on all", "[core]") {
  const int64_t rows = 4096, k = 6;
  Rng r(51);
  IndexTensor tg = IndexTensor::full({rows}, 0);
  for (int64_t i = 0; i < rows; ++i) tg[i] = r.bernoulli(0.1) ? -100 : static_cast<int32_t>(r.randint(k));
  std::vector<std::vector<float>> loss, grad;
  const int threads = num_threads();
  for (int t : {1, threads}) {
    set_num_threads(t);
    Var x = rv({rows, k}, 52, -3.f, 3.f);
    x.set_requires_grad(true);
    Var l = cross_entropy(x, tg);
    l.backward();
    loss.push_back(l.value().to_vector());
    grad.push_back(x.grad().to_vector());
  }
  set_num_threads(threads);
  CHECK(loss[0] == loss[1]);
  CHECK(grad[0] == grad[1]);
}
