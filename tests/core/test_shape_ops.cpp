// Shape ops: values on small explicit cases (torch semantics for gather and
// scatter_add), FD gradients for every op, and range/shape errors.
#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/grad_check.h"
#include "core/ops/shape_ops.h"
#include "tests/core/op_test_util.h"

using namespace caslayout;
using namespace caslayout::test;

namespace {

// 0, 1, 2, ... in the given shape: makes element moves easy to read.
Var iota(const Shape& s) {
  Tensor t(s);
  for (int64_t i = 0; i < t.numel(); ++i) t[i] = static_cast<float>(i);
  return Var(t);
}

std::vector<float> vals(const Var& v) { return v.value().to_vector(); }
std::vector<float> fl(std::initializer_list<int> xs) {  // ints spelled as floats
  std::vector<float> out;
  for (int x : xs) out.push_back(static_cast<float>(x));
  return out;
}

}  // namespace

TEST_CASE("reshape, permute, transpose: values", "[core]") {
  Var x = iota({2, 3});
  Var r = reshape(x, {3, 2});
  CHECK(r.shape() == Shape({3, 2}));
  CHECK(r.value().shares_storage(x.value()));
  CHECK(vals(transpose(x, 0, 1)) == fl({0, 3, 1, 4, 2, 5}));
  Var y = iota({2, 3, 4});
  Var p = permute(y, {2, 0, 1});  // (4, 2, 3): p[k][i][j] = y[i][j][k]
  REQUIRE(p.shape() == Shape({4, 2, 3}));
  for (int64_t i = 0; i < 2; ++i)
    for (int64_t j = 0; j < 3; ++j)
      for (int64_t k = 0; k < 4; ++k) CHECK(p.value().at({k, i, j}) == y.value().at({i, j, k}));
  Var z = iota({2, 3, 4, 5});
  Var q = permute(z, {3, 1, 0, 2});
  CHECK(q.value().at({4, 2, 1, 3}) == z.value().at({1, 2, 3, 4}));
  REQUIRE_THROWS_AS(permute(y, {0, 0, 1}), InternalError);
  REQUIRE_THROWS_AS(reshape(y, {5, 5}), InternalError);
}

TEST_CASE("concat, split, slice: values", "[core]") {
  Var a = iota({2, 2}), b = iota({2, 1});
  CHECK(vals(concat({a, b}, 1)) == fl({0, 1, 0, 2, 3, 1}));
  CHECK(vals(concat({a, b}, -1)) == fl({0, 1, 0, 2, 3, 1}));
  CHECK(vals(concat({a, a}, 0)) == fl({0, 1, 2, 3, 0, 1, 2, 3}));
  Var x = iota({2, 5});
  auto parts = split(x, {2, 0, 3}, 1);
  REQUIRE(parts.size() == 3);
  CHECK(vals(parts[0]) == fl({0, 1, 5, 6}));
  CHECK(parts[1].shape() == Shape({2, 0}));
  CHECK(vals(parts[2]) == fl({2, 3, 4, 7, 8, 9}));
  CHECK(vals(slice(x, 1, 1, 3)) == fl({1, 2, 6, 7}));
  CHECK(vals(slice(x, 0, 1, 2)) == fl({5, 6, 7, 8, 9}));
  REQUIRE_THROWS_AS(concat({a, iota({3, 1})}, 1), InternalError);
  REQUIRE_THROWS_AS(split(x, {2, 2}, 1), InternalError);
  REQUIRE_THROWS_AS(slice(x, 1, 3, 6), InternalError);
}

TEST_CASE("gather, index_select, scatter_add follow torch semantics", "[core]") {
  Var x = iota({3, 4});
  // dim 1: out[i][j] = x[i][idx[i][j]]
  CHECK(vals(gather(x, 1, IndexTensor({3, 2}, {3, 0, 1, 1, 2, 0}))) == fl({3, 0, 5, 5, 10, 8}));
  // dim 0: out[i][j] = x[idx[i][j]][j], index narrower than x in dim 1
  CHECK(vals(gather(x, 0, IndexTensor({2, 3}, {2, 0, 1, 0, 0, 2}))) == fl({8, 1, 6, 0, 1, 10}));
  CHECK(vals(index_select(x, 0, IndexTensor({3}, {2, 2, 0}))) == fl({8, 9, 10, 11, 8, 9, 10, 11, 0, 1, 2, 3}));
  CHECK(vals(index_select(x, 1, IndexTensor({2}, {3, 1}))) == fl({3, 1, 7, 5, 11, 9}));
  // dim 0 with repeats: out[idx[i][j]][j] += src[i][j]
  Var base(Tensor::zeros({2, 3})), src = iota({3, 3});
  Var s = scatter_add(base, 0, IndexTensor({3, 3}, {0, 1, 0, 1, 1, 0, 0, 0, 1}), src);
  // column 0: rows 0, 3, 6 -> targets 0, 1, 0; column 1: 1, 4, 7 -> 1, 1, 0; column 2: 2, 5, 8 -> 0, 0, 1
  CHECK(vals(s) == fl({0 + 6, 7, 2 + 5, 3, 1 + 4, 8}));
  REQUIRE_THROWS_AS(gather(x, 1, IndexTensor({3, 1}, {4, 0, 0})), InternalError);
  REQUIRE_THROWS_AS(gather(x, 1, IndexTensor({3}, {0, 0, 0})), InternalError);
  REQUIRE_THROWS_AS(index_select(x, 0, IndexTensor({1}, {-1})), InternalError);
  REQUIRE_THROWS_AS(scatter_add(base, 0, IndexTensor({1, 1}, {2}), rv({1, 1}, 1)), InternalError);
}

TEST_CASE("masked_fill and where broadcast their masks", "[core]") {
  Var x = iota({2, 3});
  Tensor cols(Shape{3});
  cols[0] = 1.f, cols[1] = 0.f, cols[2] = 1.f;
  CHECK(vals(masked_fill(x, cols, -1.f)) == fl({-1, 1, -1, -1, 4, -1}));
  Tensor rows(Shape{2, 1});
  rows[0] = 0.f, rows[1] = 1.f;
  Var b(Tensor::full({3}, 9.f));
  CHECK(vals(where(rows, x, b)) == fl({9, 9, 9, 3, 4, 5}));
  REQUIRE(where(cols, iota({2, 1}), b).shape() == Shape({2, 3}));
  REQUIRE_THROWS_AS(masked_fill(x, Tensor::zeros({2}), 0.f), InternalError);
}

TEST_CASE("shape ops: finite-difference gradients", "[grad]") {
  check("reshape", [](std::vector<Var>& v) { return reshape(v[0], {6, 2}); }, {rv({3, 4}, 1)});
  check("permute", [](std::vector<Var>& v) { return permute(v[0], {2, 0, 3, 1}); }, {rv({2, 3, 4, 2}, 2)});
  check("transpose", [](std::vector<Var>& v) { return transpose(v[0], -1, 0); }, {rv({3, 2, 4}, 3)});
  check("concat", [](std::vector<Var>& v) { return concat({v[0], v[1], v[0]}, 1); },
        {rv({2, 3, 2}, 4), rv({2, 1, 2}, 5)});
  check("split", [](std::vector<Var>& v) { return split(v[0], {1, 3}, 1)[1]; }, {rv({2, 4, 3}, 6)});
  check("slice", [](std::vector<Var>& v) { return slice(v[0], 2, 1, 3); }, {rv({2, 3, 4}, 7)});
  // Repeated indices check that the backward accumulates.
  IndexTensor gi({2, 3, 2}, {0, 2, 2, 2, 1, 0, 1, 1, 0, 0, 2, 1});
  check("gather", [&](std::vector<Var>& v) { return gather(v[0], 1, gi); }, {rv({2, 3, 2}, 8)});
  IndexTensor si({4}, {1, 0, 1, 3});
  check("index_select", [&](std::vector<Var>& v) { return index_select(v[0], 1, si); }, {rv({2, 4, 3}, 9)});
  IndexTensor sc({3, 2}, {0, 1, 0, 0, 1, 1});
  check("scatter_add", [&](std::vector<Var>& v) { return scatter_add(v[0], 0, sc, v[1]); },
        {rv({2, 2}, 10), rv({3, 2}, 11)});
  Tensor m(Shape{2, 1, 3});
  for (int64_t i = 0; i < 6; ++i) m[i] = (i % 2) ? 1.f : 0.f;
  check("masked_fill", [&](std::vector<Var>& v) { return masked_fill(v[0], m, 0.5f); }, {rv({2, 4, 3}, 12)});
  check("where", [&](std::vector<Var>& v) { return where(m, v[0], v[1]); }, {rv({4, 3}, 13), rv({2, 4, 1}, 14)});
}
