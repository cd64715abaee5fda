// TransformerBlock: finite-difference gradients of both variants, cached
// context K/V equal to uncached, dropout only in training, and padded slots not
// influencing valid ones.
#include <catch2/catch.hpp>

#include "nn/block.h"
#include "nn_test_util.h"

using namespace caslayout;
using namespace caslayout::nn;
using nn_test::check_grad;
using nn_test::mask_of;
using nn_test::rv;
using nn_test::same_bits;

namespace {

BlockConfig ada_cfg() {
  BlockConfig c;
  c.dim = 8;
  c.heads = 2;
  c.num_cross = 2;
  c.ctx_dim = 6;
  c.t_dim = 4;
  c.ffn_hidden = 12;
  return c;
}

BlockConfig reference_cfg() {
  BlockConfig c;
  c.dim = 8;
  c.heads = 2;
  c.num_cross = 1;
  c.norm = NormKind::LayerNorm;
  c.ffn = FfnKind::Gelu;
  c.qkv_bias = true;
  c.self_fusion = QkvFusion::Qkv;
  c.cross_fusion = QkvFusion::Kv;
  c.norm_context = true;
  return c;
}

std::vector<Var> with_params(std::vector<Var> in, const Module& m) {
  for (auto& v : m.parameters()) in.push_back(v);
  return in;
}

}  // namespace

TEST_CASE("TransformerBlock (AdaLN, GEGLU, 2 cross): finite differences", "[nn][grad]") {
  Rng rng(1);
  TransformerBlock blk(ada_cfg(), rng);
  Tensor km = mask_of({2, 3}, "111 110"), cm0 = mask_of({2, 4}, "1111 1100"), cm1 = mask_of({2, 2}, "11 10");
  GradCheckOptions o;
  o.max_elems = 64;  // per input: keeps the case fast with ~2k parameters
  check_grad("block ada",
             [&](std::vector<Var>& v) { return blk.forward(v[0], v[1], km, {{v[2], cm0}, {v[3], cm1}}); },
             with_params({rv({2, 3, 8}, 2), rv({2, 4}, 3), rv({2, 4, 6}, 4), rv({2, 2, 6}, 5)}, blk), o);
}

TEST_CASE("TransformerBlock (reference form): finite differences", "[nn][grad]") {
  Rng rng(6);
  TransformerBlock blk(reference_cfg(), rng);
  GradCheckOptions o;
  o.max_elems = 64;
  check_grad("block ref", [&](std::vector<Var>& v) { return blk.forward(v[0], Var(), Tensor(), {{v[1], Tensor()}}); },
             with_params({rv({1, 3, 8}, 7), rv({1, 5, 8}, 8)}, blk), o);
  CHECK(blk.named_parameters()[0].first == "norm_self.weight");
}

TEST_CASE("TransformerBlock: cached context K/V equals uncached", "[nn]") {
  Rng rng(9);
  for (const BlockConfig& cfg : {ada_cfg(), reference_cfg()}) {
    TransformerBlock blk(cfg, rng);
    blk.eval();
    Var x = rv({2, 3, 8}, 10), tau = rv({2, 4}, 11);
    std::vector<Var> ctx = {rv({2, 4, cfg.ctx_dim ? cfg.ctx_dim : 8}, 12), rv({2, 2, cfg.ctx_dim ? cfg.ctx_dim : 8}, 13)};
    ctx.resize(static_cast<size_t>(cfg.num_cross));
    NoGradGuard ng;
    std::vector<KvCache> kv;
    std::vector<CrossContext> plain, cached;
    for (int k = 0; k < cfg.num_cross; ++k) kv.push_back(blk.compute_kv(k, ctx[static_cast<size_t>(k)]));
    for (int k = 0; k < cfg.num_cross; ++k) {
      plain.push_back({ctx[static_cast<size_t>(k)], Tensor()});
      cached.push_back({Var(), Tensor(), &kv[static_cast<size_t>(k)]});
    }
    CHECK(same_bits(blk.forward(x, tau, Tensor(), plain).value(), blk.forward(x, tau, Tensor(), cached).value()));
  }
}

TEST_CASE("TransformerBlock: dropout only in training; padded slots do not leak", "[nn]") {
  BlockConfig cfg = ada_cfg();
  cfg.dropout = 0.3f;
  Rng rng(14);
  TransformerBlock blk(cfg, rng);
  Var x = rv({2, 3, 8}, 15), tau = rv({2, 4}, 16);
  std::vector<CrossContext> ctx = {{rv({2, 4, 6}, 17), Tensor()}, {rv({2, 2, 6}, 18), Tensor()}};
  Rng d1(1), d2(2);
  Tensor a = blk.forward(x, tau, Tensor(), ctx, &d1).value();
  Tensor b = blk.forward(x, tau, Tensor(), ctx, &d2).value();
  CHECK_FALSE(same_bits(a, b));
  const Tensor no_rng = blk.forward(x, tau, Tensor(), ctx).value();  // no Rng: no dropout, even in training
  blk.eval();
  CHECK(same_bits(no_rng, blk.forward(x, tau, Tensor(), ctx).value()));
  Tensor km = mask_of({2, 3}, "110 111");
  Tensor e1 = blk.forward(x, tau, km, ctx).value();
  // Changing a padded slot's input leaves every valid slot's output unchanged.
  Tensor x2 = x.value().clone();
  for (int c = 0; c < 8; ++c) x2[2 * 8 + c] += 5.f;  // batch 0, slot 2 (padded)
  Tensor e2 = blk.forward(Var(x2), tau, km, ctx).value();
  for (int64_t i = 0; i < e1.numel(); ++i)
    if (i / 8 != 2) CHECK(e1[i] == e2[i]);
  CHECK(e1[2 * 8] != e2[2 * 8]);
}
