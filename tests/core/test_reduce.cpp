#include <catch2/catch.hpp>

#include "core/grad_check.h"
#include "core/ops/reduce.h"

using namespace caslayout;

TEST_CASE("sum, mean, max over a dim and over everything: values and gradients", "[grad]") {
  Rng r(1);
  Tensor t = random_tensor({2, 3, 4}, r);
  for (int dim : {0, 1, 2, -1})
    for (bool keep : {false, true}) {
      for (auto op : {sum, mean}) {
        auto rep = grad_check("sum/mean", [&](std::vector<Var>& v) { return op(v[0], dim, keep); },
                              {Var(t.clone())});
        INFO(rep.text);
        REQUIRE(rep.ok);
      }
      // max: distinct values keep the argmax away from ties (the kink).
      Tensor d = t.clone();
      for (int64_t i = 0; i < d.numel(); ++i) d[i] = float(i * 37 % 24) * 0.1f;
      auto rep = grad_check("max", [&](std::vector<Var>& v) { return max(v[0], dim, keep); }, {Var(d)});
      INFO(rep.text);
      REQUIRE(rep.ok);
    }
  Var x(Tensor::from({2, 2}, {1, 2, 3, 4}));
  REQUIRE(sum(x, 0).value().to_vector() == std::vector<float>{4, 6});
  REQUIRE(mean(x, 1, true).value().shape() == Shape({2, 1}));
  REQUIRE(max(x, 1).value().to_vector() == std::vector<float>{2, 4});
  REQUIRE(sum_all(x).value()[0] == 10.f);
  REQUIRE(mean_all(x).value()[0] == 2.5f);
  auto rep = grad_check("sum_all", [](std::vector<Var>& v) { return sum_all(v[0]); }, {Var(t.clone())});
  REQUIRE(rep.ok);
  auto rep2 = grad_check("mean_all", [](std::vector<Var>& v) { return mean_all(v[0]); }, {Var(t.clone())});
  REQUIRE(rep2.ok);
}
