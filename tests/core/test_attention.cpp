// Fused attention against attention composed from primitive ops (reshape,
// permute, bmm, softmax with a mask), forward and every gradient, for self- and
// cross-attention with key-padding and attention masks; FD gradients; masking
// invariants; and a [bench] of the docs/design/performance.md shape.
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "core/grad_check.h"
#include "core/ops/attention.h"
#include "core/ops/elementwise.h"
#include "core/ops/gemm_kernels.h"
#include "core/ops/matmul.h"
#include "core/ops/shape_ops.h"
#include "core/ops/softmax.h"
#include "tests/core/op_test_util.h"

using namespace caslayout;
using namespace caslayout::test;

namespace {

// A random 0/1 tensor with roughly `keep` of its entries 1.
Tensor random_mask(const Shape& s, uint64_t seed, double keep) {
  Rng r(seed);
  Tensor m(s);
  for (int64_t i = 0; i < m.numel(); ++i) m[i] = r.bernoulli(keep) ? 1.f : 0.f;
  return m;
}

// (B, N, H·D) -> (B, H, N, D)
Var split_heads(const Var& x, int heads) {
  const int64_t b = x.size(0), n = x.size(1), d = x.size(2) / heads;
  return permute(reshape(x, {b, n, heads, d}), {0, 2, 1, 3});
}

// The reference: every step an autograd op of its own.
Var composed_attention(const Var& q, const Var& k, const Var& v, int heads, const Tensor& key_mask,
                       const Tensor& attn_mask) {
  const int64_t b = q.size(0), nq = q.size(1), nk = k.size(1), d = q.size(2) / heads;
  const int64_t dv = v.size(2) / heads;
  Var s = scale(bmm(split_heads(q, heads), split_heads(k, heads), false, true),
                1.f / std::sqrt(static_cast<float>(d)));  // (B, H, Nq, Nk)
  Tensor mask;
  if (key_mask.defined() || attn_mask.defined()) {
    mask = Tensor(Shape{b, heads, nq, nk});
    for (int64_t bi = 0; bi < b; ++bi)
      for (int64_t h = 0; h < heads; ++h)
        for (int64_t i = 0; i < nq; ++i)
          for (int64_t j = 0; j < nk; ++j) {
            float m = key_mask.defined() ? key_mask.at({bi, j}) : 1.f;
            if (attn_mask.defined())
              m *= attn_mask.ndim() == 2 ? attn_mask.at({i, j}) : attn_mask.at({bi, i, j});
            mask[((bi * heads + h) * nq + i) * nk + j] = m;
          }
  }
  Var o = bmm(softmax(s, mask), split_heads(v, heads));  // (B, H, Nq, Dv)
  return reshape(permute(o, {0, 2, 1, 3}), {b, nq, heads * dv});
}

struct Case {
  const char* name;
  int64_t b, nq, nk, heads, d, dv;
  bool key_mask;
  int attn_mask_dims;  // 0 none, 2 (Nq, Nk), 3 (B, Nq, Nk)
};

void compare_fused_composed(const Case& c) {
  INFO(c.name);
  Var q = leaf({c.b, c.nq, c.heads * c.d}, 1, -2.f, 2.f);
  Var k = leaf({c.b, c.nk, c.heads * c.d}, 2, -2.f, 2.f);
  Var v = leaf({c.b, c.nk, c.heads * c.dv}, 3);
  Tensor km = c.key_mask ? random_mask({c.b, c.nk}, 4, 0.7) : Tensor();
  if (c.key_mask) {
    for (int64_t j = 0; j < c.nk; ++j) km[j] = 0.f;  // batch 0: every key padded
    km[c.nk + 1] = 1.f;                               // batch 1 keeps at least one key
  }
  Tensor am;
  if (c.attn_mask_dims == 2) am = random_mask({c.nq, c.nk}, 5, 0.6);
  if (c.attn_mask_dims == 3) am = random_mask({c.b, c.nq, c.nk}, 6, 0.6);

  Rng rr(7);
  Tensor seed = random_tensor({c.b, c.nq, c.heads * c.dv}, rr);
  Var fused = attention(q, k, v, static_cast<int>(c.heads), km, am);
  fused.backward(seed);
  std::vector<Tensor> g_fused = {q.grad().clone(), k.grad().clone(), v.grad().clone()};
  q.clear_grad();
  k.clear_grad();
  v.clear_grad();
  Var ref = composed_attention(q, k, v, static_cast<int>(c.heads), km, am);
  ref.backward(seed);

  CHECK(max_rel_diff(fused.value(), ref.value()) < 1e-5);
  CHECK(max_rel_diff(g_fused[0], q.grad()) < 1e-5);
  CHECK(max_rel_diff(g_fused[1], k.grad()) < 1e-5);
  CHECK(max_rel_diff(g_fused[2], v.grad()) < 1e-5);
  for (const Tensor& g : g_fused)
    for (int64_t i = 0; i < g.numel(); ++i) REQUIRE(std::isfinite(g[i]));
}

}  // namespace

TEST_CASE("fused attention equals composed attention, forward and gradients", "[core][grad]") {
  const Case cases[] = {
      {"self, no masks", 2, 5, 5, 2, 4, 4, false, 0},
      {"self, key padding", 3, 6, 6, 2, 3, 3, true, 0},
      {"self, key padding + (Nq, Nk) attention mask", 3, 6, 6, 2, 4, 4, true, 2},
      {"cross Nq != Nk, key padding", 3, 4, 7, 3, 2, 2, true, 0},
      {"cross, (B, Nq, Nk) mask, Dv != D", 2, 5, 3, 2, 3, 5, false, 3},
      {"cross, key padding + (B, Nq, Nk) mask", 3, 3, 8, 1, 6, 6, true, 3},
      // Large enough for the (b, h) loop to run on several threads.
      {"threaded cross with masks", 8, 16, 24, 4, 8, 8, true, 2},
  };
  for (const Case& c : cases) compare_fused_composed(c);
  // The same with the per-(b, h) products on the GEMM kernels (the default of a
  // build whose Eigen is SSE2-only), at every kernel level the CPU runs.
  const bool saved = attention_uses_kernels();
  const gemm_kernels::Level level = gemm_kernels::level();
  for (gemm_kernels::Level l : {gemm_kernels::Level::avx512, gemm_kernels::Level::avx2}) {
    if (!gemm_kernels::cpu_supports(l)) continue;
    gemm_kernels::set_level(l);
    set_attention_uses_kernels(true);
    REQUIRE(attention_uses_kernels());
    INFO("attention products on the " << gemm_kernels::level_name(l) << " kernels");
    for (const Case& c : cases) compare_fused_composed(c);
  }
  gemm_kernels::set_level(level);
  set_attention_uses_kernels(saved);
}

TEST_CASE("fused attention: finite-difference gradients with masks", "[grad]") {
  Tensor km = mask_of({2, 5}, "11010 00000");  // batch 1 fully padded
  Tensor am = mask_of({3, 5}, "10111 11101 00111");
  GradCheckOptions opt;
  for (int variant = 0; variant < 3; ++variant) {
    const Tensor k_mask = variant >= 1 ? km : Tensor();
    const Tensor a_mask = variant == 2 ? am : Tensor();
    auto rep = grad_check(
        "attention",
        [&](std::vector<Var>& in) { return attention(in[0], in[1], in[2], 2, k_mask, a_mask); },
        {leaf({2, 3, 4}, 11), leaf({2, 5, 4}, 12), leaf({2, 5, 6}, 13)}, opt);
    INFO("variant " << variant << "\n" << rep.text);
    REQUIRE(rep.ok);
  }
}

TEST_CASE("attention on fused projections equals attention on the split parts, values and gradients",
          "[core][grad]") {
  Tensor km = mask_of({2, 5}, "11010 11111");
  // Self-attention from one (B, N, 3C) tensor.
  Var qkv = leaf({2, 5, 12}, 21);
  auto parts = split(qkv, {4, 4, 4}, -1);
  Tensor seed = leaf({2, 5, 4}, 22).value();
  Var fused = attention_qkv(qkv, 2, km);
  Var ref = attention(parts[0], parts[1], parts[2], 2, km);
  REQUIRE(max_rel_diff(fused.value(), ref.value()) < 1e-6);
  fused.backward(seed);
  Tensor g_fused = qkv.grad().clone();
  qkv.zero_grad();
  ref.backward(seed);
  REQUIRE(max_rel_diff(g_fused, qkv.grad()) < 1e-6);
  // Cross-attention with k and v from one (B, Nk, 2C) tensor.
  Var q = leaf({2, 3, 4}, 23), kv = leaf({2, 5, 8}, 24);
  auto kvp = split(kv, {4, 4}, -1);
  Var f2 = attention_kv(q, kv, 2, km), r2 = attention(q, kvp[0], kvp[1], 2, km);
  REQUIRE(max_rel_diff(f2.value(), r2.value()) < 1e-6);
  Tensor seed2 = leaf({2, 3, 4}, 25).value();
  f2.backward(seed2);
  Tensor gq = q.grad().clone(), gkv = kv.grad().clone();
  q.zero_grad();
  kv.zero_grad();
  r2.backward(seed2);
  REQUIRE(max_rel_diff(gq, q.grad()) < 1e-6);
  REQUIRE(max_rel_diff(gkv, kv.grad()) < 1e-6);
  auto rep = grad_check("attention_qkv", [&](std::vector<Var>& in) { return attention_qkv(in[0], 2, km); },
                        {leaf({2, 5, 12}, 26)});
  INFO(rep.text);
  REQUIRE(rep.ok);
  REQUIRE_THROWS_AS(attention_qkv(leaf({2, 5, 10}, 1), 2), InternalError);
  REQUIRE_THROWS_AS(attention_kv(q, leaf({2, 5, 6}, 1), 2), InternalError);
}

TEST_CASE("attention: masked keys get zero weight; all-masked queries output 0", "[core]") {
  const int64_t b = 2, nq = 3, nk = 4, heads = 2, d = 2;
  Var q = leaf({b, nq, heads * d}, 21), k = leaf({b, nk, heads * d}, 22), v = leaf({b, nk, heads * d}, 23);
  Tensor km = mask_of({b, nk}, "1010 0000");
  Tensor am = mask_of({nq, nk}, "1111 0101 1000");
  Var out = attention(q, k, v, static_cast<int>(heads), km, am);
  Rng rr(24);
  out.backward(random_tensor(out.shape(), rr));

  // Perturbing a masked key/value leaves the output unchanged and gets no gradient.
  Var v2(v.value().clone()), k2(k.value().clone());
  for (int64_t c = 0; c < heads * d; ++c) {
    v2.value()[(0 * nk + 1) * heads * d + c] += 5.f;  // batch 0, key 1: padded
    k2.value()[(0 * nk + 3) * heads * d + c] -= 3.f;  // batch 0, key 3: padded
  }
  Var out2 = attention(q, k2, v2, static_cast<int>(heads), km, am);
  REQUIRE(max_rel_diff(out2.value(), out.value()) == 0.0);
  for (int64_t key : {1, 3})
    for (int64_t c = 0; c < heads * d; ++c) {
      CHECK(v.grad()[key * heads * d + c] == 0.f);
      CHECK(k.grad()[key * heads * d + c] == 0.f);
    }
  // Query 1 of batch 0 may only see keys 1 and 3 (both padded); query 2 sees key 0 only.
  for (int64_t c = 0; c < heads * d; ++c) {
    CHECK(out.value()[(0 * nq + 1) * heads * d + c] == 0.f);
    CHECK(q.grad()[(0 * nq + 1) * heads * d + c] == 0.f);
    CHECK(out.value()[(0 * nq + 2) * heads * d + c] == Approx(v.value()[c]).epsilon(1e-6));
  }
  // Batch 1 has no valid key at all: zero output and finite (zero) gradients.
  for (int64_t i = nq * heads * d; i < 2 * nq * heads * d; ++i) {
    CHECK(out.value()[i] == 0.f);
    CHECK(q.grad()[i] == 0.f);
  }
  for (const Tensor* g : {&q.grad(), &k.grad(), &v.grad()})
    for (int64_t i = 0; i < g->numel(); ++i) REQUIRE(std::isfinite((*g)[i]));
}

TEST_CASE("attention without grad gives the same output and builds no graph", "[core]") {
  Var q = leaf({3, 5, 8}, 31), k = leaf({3, 6, 8}, 32), v = leaf({3, 6, 8}, 33);
  Tensor km = random_mask({3, 6}, 34, 0.7);
  Tensor with_grad = attention(q, k, v, 2, km).value();
  NoGradGuard ng;
  Var out = attention(q, k, v, 2, km);
  REQUIRE_FALSE(out.requires_grad());
  REQUIRE(max_rel_diff(out.value(), with_grad) == 0.0);
}

TEST_CASE("attention over an empty key set outputs 0", "[core]") {
  Var q = leaf({2, 3, 4}, 46), k = leaf({2, 0, 4}, 47), v = leaf({2, 0, 4}, 48);
  Var out = attention(q, k, v, 2);
  REQUIRE(out.shape() == Shape({2, 3, 4}));
  for (int64_t i = 0; i < out.numel(); ++i) CHECK(out.value()[i] == 0.f);
  out.backward(Tensor::full(out.shape(), 1.f));  // nothing to add, and no crash
}

TEST_CASE("attention rejects mismatched shapes", "[core]") {
  Var q = leaf({2, 3, 8}, 41), k = leaf({2, 4, 8}, 42), v = leaf({2, 4, 8}, 43);
  REQUIRE_THROWS_AS(attention(q, k, v, 3), InternalError);                           // 3 ∤ 8
  REQUIRE_THROWS_AS(attention(q, leaf({2, 4, 6}, 44), v, 2), InternalError);           // q/k channels
  REQUIRE_THROWS_AS(attention(q, k, leaf({2, 5, 8}, 45), 2), InternalError);           // Nk of v
  REQUIRE_THROWS_AS(attention(q, k, v, 2, Tensor::zeros({2, 3})), InternalError);    // key mask
  REQUIRE_THROWS_AS(attention(q, k, v, 2, Tensor(), Tensor::zeros({4, 3})), InternalError);
}

TEST_CASE("attention at the docs/design/performance.md shape", "[bench]") {
  // B 64, 8 heads, Nq 32, Nk 64, D 32 (cross-attention of the denoiser).
  const int64_t b = 64, nq = 32, nk = 64, heads = 8, d = 32;
  Var q = leaf({b, nq, heads * d}, 51), k = leaf({b, nk, heads * d}, 52), v = leaf({b, nk, heads * d}, 53);
  Tensor km = random_mask({b, nk}, 54, 0.8);
  Rng rr(55);
  Tensor seed = random_tensor({b, nq, heads * d}, rr);
  const double flops_fwd = 2.0 * 2 * b * heads * nq * nk * d, flops_bwd = 2 * flops_fwd;
  auto time_ms = [](auto&& f) {
    double best = 1e30;
    for (int rep = 0; rep < 10; ++rep) {
      auto t0 = std::chrono::steady_clock::now();
      f();
      best = std::min(best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    return best;
  };
  double fwd_nograd = time_ms([&] {
    NoGradGuard ng;
    attention(q, k, v, static_cast<int>(heads), km);
  });
  double fwd = time_ms([&] { attention(q, k, v, static_cast<int>(heads), km); });
  double fwd_bwd = time_ms([&] {
    Var o = attention(q, k, v, static_cast<int>(heads), km);
    o.backward(seed);
  });
  std::printf("attention B%lld H%lld Nq%lld Nk%lld D%lld: fwd(no grad) %.3f ms (%.1f GFLOP/s), "
              "fwd %.3f ms, fwd+bwd %.3f ms (%.1f GFLOP/s)\n",
              (long long)b, (long long)heads, (long long)nq, (long long)nk, (long long)d, fwd_nograd,
              flops_fwd / fwd_nograd * 1e-6, fwd, fwd_bwd, (flops_fwd + flops_bwd) / fwd_bwd * 1e-6);
  SUCCEED();
}
