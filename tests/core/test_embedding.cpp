// embedding: rows picked by id, (..., C) output shapes, gradients that
// accumulate over repeated ids, and id range checks.
#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/grad_check.h"
#include "core/ops/embedding.h"

using namespace caslayout;

TEST_CASE("embedding picks weight rows and appends the width", "[core]") {
  Rng r(1);
  Var w(random_tensor({5, 3}, r));
  IndexTensor ids({2, 2}, {4, 0, 4, 2});
  Var y = embedding(w, ids);
  REQUIRE(y.shape() == Shape({2, 2, 3}));
  for (int64_t i = 0; i < 4; ++i)
    for (int64_t c = 0; c < 3; ++c) CHECK(y.value()[i * 3 + c] == w.value().at({ids[i], c}));
  REQUIRE(embedding(w, IndexTensor({3}, {1, 1, 1})).shape() == Shape({3, 3}));
  REQUIRE_THROWS_AS(embedding(w, IndexTensor({1}, {5})), InternalError);
  REQUIRE_THROWS_AS(embedding(w, IndexTensor({1}, {-1})), InternalError);
  REQUIRE_THROWS_AS(embedding(w, IndexTensor({1, 1, 1, 1}, {0})), InternalError);
}

TEST_CASE("embedding: finite-difference gradient with repeated ids", "[grad]") {
  Rng r(2);
  IndexTensor ids({2, 3}, {1, 3, 1, 0, 3, 3});  // id 2 unused: its gradient stays 0
  auto rep = grad_check("embedding", [&](std::vector<Var>& v) { return embedding(v[0], ids); },
                        {Var(random_tensor({4, 5}, r))});
  INFO(rep.text);
  REQUIRE(rep.ok);
}
