#pragma once
// Helpers the op tests of tests/core share: random inputs, 0/1 masks, and a
// gradient check as a Catch2 requirement.
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "core/grad_check.h"
#include "core/rng.h"
#include "core/var.h"

namespace caslayout::test {

// A Var of shape s with entries uniform in [lo, hi) drawn from seed.
inline Var rv(const Shape& s, uint64_t seed, float lo = -1.f, float hi = 1.f) {
  Rng r(seed);
  return Var(random_tensor(s, r, lo, hi));
}

// The same as a leaf that records its gradient (for tests that call backward themselves).
inline Var leaf(const Shape& s, uint64_t seed, float lo = -1.f, float hi = 1.f) {
  Rng r(seed);
  return Var(random_tensor(s, r, lo, hi), true);
}

// A 0/1 mask written as a string of '0'/'1' (spaces ignored). Masks are spelled
// this way, not as float brace lists: GCC 12.2 with -march=native miscompiles some
// constant initializer lists (a wrong vpbroadcastq), which corrupted test masks.
inline Tensor mask_of(const Shape& s, const char* bits) {
  std::vector<float> v;
  for (const char* c = bits; *c; ++c)
    if (*c == '0' || *c == '1') v.push_back(*c == '1' ? 1.f : 0.f);
  return Tensor::from(s, v);
}

// Finite differences against the op's backward; the report is shown on failure.
inline void check(const std::string& name, const std::function<Var(std::vector<Var>&)>& fn, std::vector<Var> in,
                  GradCheckOptions o = {}) {
  auto rep = grad_check(name, fn, std::move(in), o);
  INFO(rep.text);
  REQUIRE(rep.ok);
}

}  // namespace caslayout::test
