#pragma once
// Small helpers shared by the nn tests.
#include <catch2/catch.hpp>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>

#include "core/error.h"
#include "core/grad_check.h"

namespace nn_test {

inline caslayout::Var rv(const caslayout::Shape& s, uint64_t seed, float lo = -1.f, float hi = 1.f) {
  caslayout::Rng r(seed);
  return caslayout::Var(caslayout::random_tensor(s, r, lo, hi), true);
}

inline void check_grad(const std::string& name, const std::function<caslayout::Var(std::vector<caslayout::Var>&)>& fn,
                       std::vector<caslayout::Var> in, caslayout::GradCheckOptions o = {}) {
  auto rep = caslayout::grad_check(name, fn, std::move(in), o);
  INFO(rep.text);
  REQUIRE(rep.ok);
}

// A 0/1 mask spelled as '0'/'1' characters (spaces ignored); see
// tests/core/test_attention.cpp for why masks are not brace lists.
inline caslayout::Tensor mask_of(const caslayout::Shape& s, const char* bits) {
  std::vector<float> v;
  for (const char* c = bits; *c; ++c)
    if (*c == '0' || *c == '1') v.push_back(*c == '1' ? 1.f : 0.f);
  return caslayout::Tensor::from(s, v);
}

inline std::string tmp_path(const std::string& name) {
  std::filesystem::path dir = std::filesystem::path(CASLAYOUT_BINARY_DIR) / "test_tmp" / "nn";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

// Bitwise equality of two tensors' contents.
inline bool same_bits(const caslayout::Tensor& a, const caslayout::Tensor& b) {
  return a.shape() == b.shape() &&
         std::memcmp(a.data(), b.data(), static_cast<size_t>(a.numel()) * sizeof(float)) == 0;
}

template <typename F>
std::string input_error(F&& fn) {
  try {
    fn();
  } catch (const caslayout::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace nn_test
