// Finite-difference gradient checks of the nn layers with their own math
// (GEGLU, AdaLN, MultiHeadAttention in all fusions), and each fused layer
// against the same computation composed from core ops, forward and gradients.
#include <catch2/catch.hpp>
#include <map>

#include "core/ops/attention.h"
#include "core/ops/elementwise.h"
#include "core/ops/layer_norm.h"
#include "core/ops/matmul.h"
#include "core/ops/reduce.h"
#include "core/ops/shape_ops.h"
#include "core/ops/softmax.h"
#include "nn/ada_ln.h"
#include "nn/ada_norm_op.h"
#include "nn/attention.h"
#include "nn/feed_forward.h"
#include "nn/geglu_op.h"
#include "nn_test_util.h"

using namespace caslayout;
using namespace caslayout::nn;
using nn_test::check_grad;
using nn_test::mask_of;
using nn_test::rv;

namespace {

std::map<std::string, Var> params_of(const Module& m) {
  std::map<std::string, Var> out;
  for (auto& [n, v] : m.named_parameters()) out.emplace(n, v);
  return out;
}

std::vector<Var> with_params(std::vector<Var> inputs, const Module& m) {
  for (auto& v : m.parameters()) inputs.push_back(v);
  return inputs;
}

// Runs fn twice on fresh-gradient copies of `inputs` sharing values, seeding
// both with the same random R, and compares outputs and every input gradient.
void compare(const std::string& name, const std::function<Var(std::vector<Var>&)>& fused,
             const std::function<Var(std::vector<Var>&)>& composed, std::vector<Var> inputs, double tol = 1e-5) {
  std::vector<Tensor> grads[2];
  Tensor outs[2];
  for (int pass = 0; pass < 2; ++pass) {
    for (auto& v : inputs) {
      v.set_requires_grad(true);
      v.clear_grad();
    }
    Var out = (pass == 0 ? fused : composed)(inputs);
    Rng r(77);
    out.backward(random_tensor(out.shape(), r));
    outs[pass] = out.value().clone();
    for (auto& v : inputs) grads[pass].push_back(v.has_grad() ? v.grad().clone() : Tensor::zeros(v.shape()));
  }
  INFO(name);
  CHECK(max_rel_diff(outs[0], outs[1]) < tol);
  for (size_t i = 0; i < inputs.size(); ++i) {
    INFO("gradient of input " << i << " " << inputs[i].shape().str());
    CHECK(max_rel_diff(grads[0][i], grads[1][i]) < tol);
  }
}

// ---- composed references -------------------------------------------------

Var geglu_composed(const Var& h) {
  const int64_t hid = h.shape().back() / 2;
  auto parts = split(h, {hid, hid}, -1);
  return mul(parts[0], gelu(parts[1]));
}

Var ada_composed(const Var& x, const Var& ss) {
  const int64_t b = x.size(0), c = x.shape().back();
  Shape s1;
  s1.push_back(b);
  for (int i = 1; i < x.shape().ndim() - 1; ++i) s1.push_back(1);
  s1.push_back(c);
  Var gamma = reshape(slice(ss, 1, 0, c), s1), beta = reshape(slice(ss, 1, c, 2 * c), s1);
  return add(mul(layer_norm(x), add_scalar(gamma, 1.f)), beta);
}

// (B, N, H·D) -> (B, H, N, D)
Var split_heads(const Var& x, int heads) {
  const int64_t b = x.size(0), n = x.size(1), d = x.size(2) / heads;
  return permute(reshape(x, {b, n, heads, d}), {0, 2, 1, 3});
}

// Attention from primitives: softmax(QKᵀ/√D, mask)·V per head.
Var attention_composed(const Var& q, const Var& k, const Var& v, int heads, const Tensor& key_mask,
                       const Tensor& attn_mask) {
  const int64_t b = q.size(0), nq = q.size(1), nk = k.size(1), d = q.size(2) / heads;
  Var s = scale(bmm(split_heads(q, heads), split_heads(k, heads), false, true), 1.f / std::sqrt(float(d)));
  Tensor mask = Tensor::full(Shape{b, heads, nq, nk}, 1.f);
  for (int64_t bi = 0; bi < b; ++bi)
    for (int64_t h = 0; h < heads; ++h)
      for (int64_t i = 0; i < nq; ++i)
        for (int64_t j = 0; j < nk; ++j) {
          float m = 1.f;
          if (key_mask.defined()) m *= key_mask[bi * nk + j];
          if (attn_mask.defined())
            m *= attn_mask.ndim() == 2 ? attn_mask[i * nk + j] : attn_mask[(bi * nq + i) * nk + j];
          mask[((bi * heads + h) * nq + i) * nk + j] = m;
        }
  Var o = bmm(softmax(s, mask), split_heads(v, heads));
  return reshape(permute(o, {0, 2, 1, 3}), {b, nq, v.size(2)});
}

// The module's computation re-done from its own parameters.
Var mha_composed(const MultiHeadAttention& m, const Var& x, const Var& ctx, const Tensor& km, const Tensor& am) {
  auto p = params_of(m);
  const AttentionConfig& c = m.config();
  auto lin = [&p](const std::string& name, const Var& in) {
    auto b = p.find(name + ".bias");
    return linear(in, p.at(name + ".weight"), b == p.end() ? Var() : b->second);
  };
  Var q, k, v;
  if (c.fusion == QkvFusion::Qkv) {
    auto parts = split(lin("wqkv", x), {c.dim, c.dim, c.dim}, -1);
    q = parts[0], k = parts[1], v = parts[2];
  } else if (c.fusion == QkvFusion::Kv) {
    q = lin("wq", x);
    auto parts = split(lin("wkv", ctx), {c.dim, c.dim}, -1);
    k = parts[0], v = parts[1];
  } else {
    q = lin("wq", x), k = lin("wk", ctx), v = lin("wv", ctx);
  }
  return lin("wo", attention_composed(q, k, v, c.heads, km, am));
}

}  // namespace

TEST_CASE("geglu: finite differences and composed equivalence", "[nn][grad]") {
  check_grad("geglu", [](std::vector<Var>& v) { return geglu(v[0]); }, {rv({2, 3, 8}, 1, -2.f, 2.f)});
  compare("geglu vs split/gelu/mul", [](std::vector<Var>& v) { return geglu(v[0]); },
          [](std::vector<Var>& v) { return geglu_composed(v[0]); }, {rv({5, 12}, 2, -3.f, 3.f)});
  CHECK_THROWS_AS(geglu(rv({2, 5}, 3)), InternalError);
}

TEST_CASE("ada_layer_norm: finite differences and composed equivalence", "[nn][grad]") {
  auto f = [](std::vector<Var>& v) { return ada_layer_norm(v[0], v[1]); };
  check_grad("ada_layer_norm 3-D", f, {rv({2, 3, 6}, 4, -2.f, 2.f), rv({2, 12}, 5)});
  check_grad("ada_layer_norm 2-D", f, {rv({3, 5}, 6, -2.f, 2.f), rv({3, 10}, 7)});
  compare("ada_layer_norm vs layer_norm·(1+γ)+β", f,
          [](std::vector<Var>& v) { return ada_composed(v[0], v[1]); },
          {rv({3, 4, 16}, 8, -3.f, 3.f), rv({3, 32}, 9)});
  CHECK_THROWS_AS(ada_layer_norm(rv({2, 3, 6}, 1), rv({2, 6}, 2)), InternalError);
}

TEST_CASE("AdaLN module: gradients reach x, tau and the projection", "[nn][grad]") {
  Rng rng(10);
  AdaLN ada(6, 4, rng);
  check_grad("AdaLN", [&ada](std::vector<Var>& v) { return ada.forward(v[0], v[1]); },
             with_params({rv({2, 3, 6}, 11, -2.f, 2.f), rv({2, 4}, 12, -2.f, 2.f)}, ada));
  CHECK(ada.named_parameters()[0].first == "proj.weight");
  CHECK(ada.named_parameters()[0].second.shape() == Shape({12, 4}));
}

TEST_CASE("feed-forward networks: gradients", "[nn][grad]") {
  Rng rng(13);
  GegluFfn geglu_ffn(4, 6, rng);
  GeluFfn gelu_ffn(4, 6, rng);
  check_grad("GegluFfn", [&](std::vector<Var>& v) { return geglu_ffn.forward(v[0]); },
             with_params({rv({2, 3, 4}, 14, -2.f, 2.f)}, geglu_ffn));
  check_grad("GeluFfn", [&](std::vector<Var>& v) { return gelu_ffn.forward(v[0]); },
             with_params({rv({2, 3, 4}, 15, -2.f, 2.f)}, gelu_ffn));
  CHECK(geglu_ffn.num_parameters() == 4 * 12 + 12 + 6 * 4 + 4);
}

TEST_CASE("MultiHeadAttention equals its composed form, all fusions, with masks", "[nn][grad]") {
  const int64_t b = 2, n = 4, m = 5, c = 8;
  // Batch 1 has its last two keys padded; the attention mask blocks some pairs,
  // and query 3 of batch 1 ends with no key at all (output = bias only).
  Tensor km = mask_of({b, m}, "11111 11100");
  Tensor am = mask_of({b, n, m}, "11111 10111 01111 11110   11111 11011 01111 00011");
  for (QkvFusion fusion : {QkvFusion::None, QkvFusion::Kv, QkvFusion::Qkv}) {
    const bool self = fusion == QkvFusion::Qkv;
    Rng rng(20 + static_cast<int>(fusion));
    AttentionConfig cfg{c, 2, self ? c : 6, false, true, fusion};
    if (fusion == QkvFusion::Kv) cfg.qkv_bias = true;  // the reference's form
    MultiHeadAttention mha(cfg, rng);
    const Tensor kms = self ? mask_of({b, n}, "1111 1110") : km;
    const Tensor ams = self ? Tensor() : am;
    INFO(mha.type_name());
    std::vector<Var> in = with_params({rv({b, n, c}, 30), rv({b, self ? n : m, cfg.kv_dim}, 31)}, mha);
    auto fused = [&](std::vector<Var>& v) {
      return self ? mha.forward_self(v[0], kms, ams) : mha.forward(v[0], v[1], kms, ams);
    };
    auto composed = [&](std::vector<Var>& v) { return mha_composed(mha, v[0], self ? v[0] : v[1], kms, ams); };
    if (self) in.erase(in.begin() + 1);
    compare(mha.type_name(), fused, composed, in);
  }
}

TEST_CASE("MultiHeadAttention: finite differences, self and cross", "[nn][grad]") {
  Rng rng(40);
  MultiHeadAttention cross(AttentionConfig{6, 2, 4}, rng);
  Tensor km = mask_of({2, 3}, "111 110");
  check_grad("MHA cross", [&](std::vector<Var>& v) { return cross.forward(v[0], v[1], km); },
             with_params({rv({2, 3, 6}, 41), rv({2, 3, 4}, 42)}, cross));
  MultiHeadAttention self(AttentionConfig{6, 3, 0, true, true, QkvFusion::Qkv}, rng);
  check_grad("MHA self fused", [&](std::vector<Var>& v) { return self.forward_self(v[0]); },
             with_params({rv({1, 4, 6}, 43)}, self));
}

TEST_CASE("MultiHeadAttention: cached K/V equals uncached", "[nn]") {
  Rng rng(50);
  for (QkvFusion fusion : {QkvFusion::None, QkvFusion::Kv}) {
    MultiHeadAttention mha(AttentionConfig{16, 4, 12, false, true, fusion}, rng);
    Var x = rv({3, 7, 16}, 51), ctx = rv({3, 9, 12}, 52);
    Tensor km = Tensor::full({3, 9}, 1.f);
    km[9 + 8] = 0.f;
    NoGradGuard ng;  // as in sampling
    const KvCache kv = mha.compute_kv(ctx);
    CHECK(kv.k.shape() == Shape({3, 9, 16}));
    Tensor uncached = mha.forward(x, ctx, km).value();
    for (int step = 0; step < 3; ++step) {  // reused across steps, the query changing
      Tensor cached = mha.forward(x, kv, km).value();
      CHECK(nn_test::same_bits(cached, uncached));
      x = Var(add(x, Var(Tensor::full({1}, 0.1f))).value());
      uncached = mha.forward(x, ctx, km).value();
    }
  }
  MultiHeadAttention fused(AttentionConfig{8, 2, 0, false, true, QkvFusion::Qkv}, rng);
  CHECK_THROWS_AS(fused.compute_kv(rv({1, 2, 8}, 1)), InternalError);
  CHECK_THROWS_AS(fused.forward(rv({1, 2, 8}, 1), rv({1, 2, 8}, 2)), InternalError);
}
