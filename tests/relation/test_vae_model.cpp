// The relation VAE network: in-out attention for nodes without edges, finite
// differences (latents and weights), node-permutation equivariance without slot
// codes, padding isolation, the latent gradient for completion guidance, the
// slot scatter for co-training, and a state round trip.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>

#include "core/grad_check.h"
#include "core/ops/reduce.h"
#include "relation/vae_loss.h"
#include "relation/vae_model.h"
#include "vae_test_util.h"

using namespace caslayout;
using namespace caslayout::relation;
using namespace caslayout::relation::test;

namespace {

const data::Vocab& bedroom() { return data::builtin_vocab("bedroom"); }

VaeBatch hand_batch(const VaeConfig& cfg, int pad_to = 0) {
  static const data::Room room = hand_room();
  static const RelationGraph g = hand_graph();
  VaeBatchSpec s = vae_batch_spec(cfg, bedroom(), unit_bounds());
  s.pad_to = pad_to;
  return make_vae_batch({{&room, &g, {}}}, s);
}

Var param(const nn::Module& m, const std::string& name) {
  for (const auto& [n, v] : m.named_parameters())
    if (n == name) return v;
  FAIL("no parameter " << name);
  return Var();
}

bool all_finite(const Tensor& t) {
  for (int64_t i = 0; i < t.numel(); ++i)
    if (!std::isfinite(t[i])) return false;
  return true;
}

// max |a - b| over the rows/pairs of real nodes only.
double max_diff_rows(const Tensor& a, const Tensor& b, int64_t Na, int64_t Nb, int64_t n, int64_t width) {
  double d = 0;
  for (int64_t i = 0; i < n; ++i)
    for (int64_t k = 0; k < width; ++k) d = std::max(d, double(std::fabs(a[i * width + k] - b[i * width + k])));
  (void)Na, (void)Nb;
  return d;
}

double max_diff_pairs(const Tensor& a, const Tensor& b, int64_t Na, int64_t Nb, int64_t n, int64_t K) {
  double d = 0;
  for (int64_t i = 0; i < n; ++i)
    for (int64_t j = 0; j < n; ++j)
      for (int64_t k = 0; k < K; ++k)
        d = std::max(d, double(std::fabs(a[(i * Na + j) * K + k] - b[(i * Nb + j) * K + k])));
  return d;
}

// Finite differences on the VAE's float32 losses (of order 10): a larger step
// keeps FD noise below the tolerance; 64 elements per tensor keep it fast.
GradCheckOptions fd_options() {
  GradCheckOptions opt;
  opt.max_elems = 64;
  opt.eps_scale = 1e-2;
  return opt;
}

}  // namespace

TEST_CASE("vae in-out attention: a node without edges of a direction gets exactly 0", "[vae]") {
  VaeConfig cfg = tiny_config(bedroom().num_node_types(), 16);
  Rng rng(11);
  VaeInOutBlock block(cfg, rng);
  const VaeBatch vb = hand_batch(cfg, 8);  // 6 nodes + 2 padding
  const InOutContext ctx = make_in_out_context(vb.edge_tokens, vb.edge_mask);
  Var x(random_tensor({1, 8, cfg.d_model}, rng), true);
  const Tensor in = block.edge_term(x, ctx, true).value();
  const Tensor out = block.edge_term(x, ctx, false).value();
  auto row_abs = [&](const Tensor& t, int i) {
    double s = 0;
    for (int k = 0; k < cfg.d_model; ++k) s += std::fabs(t[i * cfg.d_model + k]);
    return s;
  };
  // Incoming: 0 <- 1, 2; 2 <- 1; 4 <- 0, 1; 5 <- 2. None into 1, 3 (wardrobe) and padding.
  for (int i : {1, 3, 6, 7}) CHECK(row_abs(in, i) == 0.0);
  for (int i : {0, 2, 4, 5}) CHECK(row_abs(in, i) > 1e-3);
  // Outgoing: 0 -> 4; 1 -> 0, 2, 4; 2 -> 0, 5. None from 3 and the walls.
  for (int i : {3, 4, 5, 6, 7}) CHECK(row_abs(out, i) == 0.0);
  for (int i : {0, 1, 2}) CHECK(row_abs(out, i) > 1e-3);

  // The whole block and encoder stay finite, values and gradients, for every node.
  Var y = block.forward(x, ctx, vb.nodes.node_mask);
  sum_all(y).backward();
  CHECK(all_finite(y.value()));
  CHECK(all_finite(x.grad()));
  RelationVae vae(cfg, rng);
  const VaePosterior post = vae.encode(vb);
  CHECK(all_finite(post.mu.value()));
  CHECK(all_finite(post.logvar.value()));
  // The wardrobe (no edges at all) still has a latent that depends on its type.
  const double wardrobe_mu = std::fabs(post.mu.value()[3 * cfg.latent_dim]);
  CHECK(wardrobe_mu > 0);
}

TEST_CASE("vae in-out attention: compact keys equal the dense column / row form", "[vae]") {
  VaeConfig cfg = tiny_config(bedroom().num_node_types(), 16);
  Rng rng(13);
  VaeInOutBlock block(cfg, rng);
  const VaeBatch vb = hand_batch(cfg, 8);
  const InOutContext dense = make_in_out_context(vb.edge_tokens, vb.edge_mask, EdgeKeys::Dense);
  const InOutContext compact = make_in_out_context(vb.edge_tokens, vb.edge_mask, EdgeKeys::Compact);
  CHECK(dense.in_tokens.shape() == Shape({8, 8, vb.edge_tokens.size(3)}));
  CHECK(compact.in_tokens.size(1) == 4);  // largest degree 3, rounded up to 4
  // Dense: key j of node i's incoming set is edge j -> i.
  CHECK(dense.in_mask[0 * 8 + 1] == 1.f);  // 1 -> 0
  CHECK(dense.in_mask[1 * 8 + 0] == 0.f);  // no 0 -> 1
  CHECK(dense.out_mask[1 * 8 + 2] == 1.f);  // 1 -> 2
  Var x(random_tensor({1, 8, cfg.d_model}, rng), true);
  for (bool incoming : {true, false}) {
    const Tensor a = block.edge_term(x, dense, incoming).value();
    const Tensor b = block.edge_term(x, compact, incoming).value();
    CHECK(max_rel_diff(b, a) < 1e-6);
  }
  for (const bool slot_code : {true, false}) {
    VaeConfig c2 = cfg;
    c2.use_slot_code = slot_code;
    Rng r1(5), r2(5);
    c2.compact_edges = true;
    RelationVae va(c2, r1);
    c2.compact_edges = false;
    RelationVae vd(c2, r2);
    const VaeBatch b2 = hand_batch(c2, 8);
    NoGradGuard ng;
    CHECK(max_rel_diff(va.encode(b2).mu.value(), vd.encode(b2).mu.value()) < 1e-5);
  }
}

TEST_CASE("vae: finite differences w.r.t. latents and weights", "[vae]") {
  VaeConfig cfg = tiny_config(bedroom().num_node_types(), 16, 8);
  Rng rng(21);
  RelationVae vae(cfg, rng);
  const VaeBatch vb = hand_batch(cfg, 7);
  const GradCheckOptions opt = fd_options();

  SECTION("decoded cross-entropy w.r.t. latents and decoder weights") {
    Var z(random_tensor({1, 7, cfg.latent_dim}, rng), true);
    auto rep = grad_check(
        "vae decode ce",
        [&](std::vector<Var>& in) { return relation_ce(vae.decode(in[0], vb.nodes), vb, cfg); },
        {z, param(vae, "decoder.heads.0.out.weight"), param(vae, "decoder.heads.4.subj.weight"),
         param(vae, "decoder.blocks.0.self.wqkv.weight"), param(vae, "decoder.embed.weight")},
        opt);
    INFO(rep.text);
    CHECK(rep.ok);
  }
  SECTION("total loss (sampled latents, KL) w.r.t. encoder weights") {
    auto rep = grad_check(
        "vae loss",
        [&](std::vector<Var>& in) {
          Rng draw(5);  // the same eps at every evaluation
          return vae_loss(vae, vb, draw, true).total;
        },
        {param(vae, "encoder.blocks.0.in_attn.wkv.weight"), param(vae, "encoder.blocks.1.out_attn.wq.weight"),
         param(vae, "encoder.logvar.weight"), param(vae, "encoder.embed.bias")},
        opt);
    INFO(rep.text);
    CHECK(rep.ok);
  }
}

TEST_CASE("vae: bilinear pair term — gradients, config round trip, off by default", "[vae]") {
  VaeConfig cfg = tiny_config(bedroom().num_node_types(), 16, 8);
  cfg.pair_bilinear_rank = 3;
  Rng rng(23);
  RelationVae vae(cfg, rng);
  const VaeBatch vb = hand_batch(cfg, 7);
  const GradCheckOptions opt = fd_options();
  Var z(random_tensor({1, 7, cfg.latent_dim}, rng), true);
  auto rep = grad_check(
      "vae decode ce (bilinear)",
      [&](std::vector<Var>& in) { return relation_ce(vae.decode(in[0], vb.nodes), vb, cfg); },
      {z, param(vae, "decoder.heads.0.bi_subj.1.weight"), param(vae, "decoder.heads.4.bi_ref.0.weight")}, opt);
  INFO(rep.text);
  CHECK(rep.ok);
  // Rank r adds the projections U_k, V_k for every class k of the five category heads.
  VaeConfig off = cfg;
  off.pair_bilinear_rank = 0;
  Rng rng2(23);
  RelationVae plain(off, rng2);
  size_t classes = 0;
  for (Category c : all_categories()) classes += size_t(num_values(c) + 1);
  CHECK(plain.named_parameters("").size() + 2 * classes == vae.named_parameters("").size());
  const VaeConfig back = vae_config_from_json(vae_config_to_json(cfg), "round trip");
  CHECK(back.pair_bilinear_rank == 3);
  CHECK(VaeConfig{}.pair_bilinear_rank == 0);
  nlohmann::json bad = vae_config_to_json(cfg);
  bad["pair_bilinear_rank"] = -1;
  CHECK_THROWS_AS(vae_config_from_json(bad, "bad.json"), InputError);
}

TEST_CASE("vae: edge-token MLP — gradients, nodes without edges stay 0, config round trip", "[vae]") {
  VaeConfig cfg = tiny_config(bedroom().num_node_types(), 16, 8);
  cfg.edge_mlp = true;
  Rng rng(29);
  RelationVae vae(cfg, rng);
  const VaeBatch vb = hand_batch(cfg, 8);
  const GradCheckOptions opt = fd_options();
  auto rep = grad_check(
      "vae loss (edge mlp)",
      [&](std::vector<Var>& in) {
        Rng draw(5);
        return vae_loss(vae, vb, draw, true).total;
      },
      {param(vae, "encoder.edge_embed.0.weight"), param(vae, "encoder.edge_embed.1.bias"),
       param(vae, "encoder.blocks.0.in_attn.wkv.weight")},
      opt);
  INFO(rep.text);
  CHECK(rep.ok);

  // The attentions now read d_model-wide keys, and a node without edges of a
  // direction still gets exactly 0 from that sub-layer (its row stays masked).
  VaeInOutBlock block(cfg, rng);
  InOutContext ctx = make_in_out_context(vb.edge_tokens, vb.edge_mask);
  const int64_t K = ctx.in_tokens.size(1);
  ctx.in_tokens = Var(random_tensor({8, K, cfg.d_model}, rng));
  ctx.out_tokens = Var(random_tensor({8, K, cfg.d_model}, rng));
  Var x(random_tensor({1, 8, cfg.d_model}, rng));
  const Tensor in = block.edge_term(x, ctx, true).value();
  for (int i : {1, 3, 6, 7})
    for (int k = 0; k < cfg.d_model; ++k) CHECK(in[i * cfg.d_model + k] == 0.f);

  // Two parameters more (weight + bias) for each of the two layers; off by default
  // so older checkpoints (no "edge_mlp" key) rebuild the network they were saved with.
  VaeConfig off = cfg;
  off.edge_mlp = false;
  Rng rng2(29);
  RelationVae plain(off, rng2);
  CHECK(plain.named_parameters("").size() + 4 == vae.named_parameters("").size());
  CHECK(vae_config_from_json(vae_config_to_json(cfg), "round trip").edge_mlp);
  CHECK_FALSE(VaeConfig{}.edge_mlp);
  nlohmann::json old = vae_config_to_json(cfg);
  old.erase("edge_mlp");
  CHECK_FALSE(vae_config_from_json(old, "old.json").edge_mlp);
}

TEST_CASE("vae: latent gradient for completion guidance", "[vae]") {
  VaeConfig cfg = tiny_config(bedroom().num_node_types(), 16, 8);
  Rng rng(31);
  RelationVae vae(cfg, rng);
  const VaeBatch vb = hand_batch(cfg);
  Tensor z = random_tensor({1, vb.N, cfg.latent_dim}, rng);
  double loss = 0;
  Tensor g;
  {
    NoGradGuard sampling;  // guidance runs inside sampling
    g = relation_ce_latent_grad(vae, z, vb, &loss);
  }
  REQUIRE(g.shape() == z.shape());
  for (const auto& p : vae.parameters()) {
    CHECK(!p.has_grad());  // parameters got nothing
    CHECK(p.requires_grad());  // and are trainable again
  }
  // Against central differences on a few entries.
  for (int64_t i : {0, 5, 13, 22}) {
    auto f = [&](float dz) {
      Tensor zz = z.clone();
      zz[i] += dz;
      NoGradGuard ng;
      return double(relation_ce(vae.decode(Var(zz), vb.nodes), vb, cfg).value()[0]);
    };
    const double fd = (f(1e-2f) - f(-1e-2f)) / 2e-2;
    CHECK(g[i] == Approx(fd).margin(2e-3).epsilon(2e-2));
  }
  CHECK(loss == Approx(relation_ce(vae.decode(Var(z), vb.nodes), vb, cfg).value()[0]));
  // A step against the gradient lowers the loss.
  Tensor z2 = z.clone();
  for (int64_t i = 0; i < z2.numel(); ++i) z2[i] -= 0.05f * g[i];
  double loss2 = 0;
  relation_ce_latent_grad(vae, z2, vb, &loss2);
  CHECK(loss2 < loss);
  // Only the known relations count: with no known pair the gradient is 0.
  const VaeBatch none = restrict_targets(vb, Tensor::zeros({1, vb.N}));
  const Tensor g0 = relation_ce_latent_grad(vae, z, none);
  for (int64_t i = 0; i < g0.numel(); ++i) CHECK(g0[i] == 0.f);
}

TEST_CASE("vae: node permutation equivariance without slot codes", "[vae]") {
  const std::vector<int> perm = {5, 2, 6, 0, 4, 1, 3};
  for (bool slot_code : {false, true}) {
    VaeConfig cfg = tiny_config(bedroom().num_node_types(), 16);
    cfg.use_slot_code = slot_code;
    Rng rng(41);
    RelationVae vae(cfg, rng);
    const VaeBatch a = hand_batch(cfg, 7);
    // Permuting the positions keeps each node's slot code with it; to test
    // equivariance of the network alone, the slot codes must not follow the node.
    VaeBatch b = permute_batch(a, perm);
    b.nodes.slot_code = a.nodes.slot_code.clone();
    NoGradGuard ng;
    const VaePosterior pa = vae.encode(a), pb = vae.encode(b);
    const VaeLogits la = vae.decode(pa.mu, a.nodes), lb = vae.decode(pb.mu, b.nodes);
    const int64_t N = 7, L = cfg.latent_dim;
    double dmu = 0, dlog = 0;
    for (int64_t p = 0; p < N; ++p) {
      if (a.nodes.node_mask[perm[size_t(p)]] == 0.f) continue;
      for (int64_t k = 0; k < L; ++k)
        dmu = std::max(dmu, double(std::fabs(pb.mu.value()[p * L + k] - pa.mu.value()[perm[size_t(p)] * L + k])));
    }
    for (Category c : all_categories()) {
      const int K = num_values(c) + 1;
      for (int64_t p = 0; p < N; ++p)
        for (int64_t q = 0; q < N; ++q) {
          if (a.nodes.node_mask[perm[size_t(p)]] == 0.f || a.nodes.node_mask[perm[size_t(q)]] == 0.f) continue;
          for (int k = 0; k < K; ++k)
            dlog = std::max(dlog, double(std::fabs(lb[size_t(c)].value()[(p * N + q) * K + k] -
                                                   la[size_t(c)].value()[(perm[size_t(p)] * N + perm[size_t(q)]) * K + k])));
        }
    }
    INFO("slot code " << slot_code << ": max diff mu " << dmu << ", logits " << dlog);
    if (!slot_code) {
      CHECK(dmu < 1e-5);
      CHECK(dlog < 1e-5);
    } else {
      CHECK(dmu > 1e-3);  // the check can fail: slot codes do break the symmetry
    }
  }
}

TEST_CASE("vae: padding nodes do not influence real nodes", "[vae]") {
  VaeConfig cfg = tiny_config(bedroom().num_node_types(), 16);
  Rng rng(51);
  RelationVae vae(cfg, rng);
  const VaeBatch tight = hand_batch(cfg);  // N = 6, no padding
  VaeBatch padded = hand_batch(cfg, 10);
  // Garbage in every padding position: features and tokens (their masks stay 0).
  const int64_t N = 10, V = cfg.vocab_size, P = cfg.slot_code_dim, E = padded.edge_tokens.size(3);
  for (int64_t i = 6; i < N; ++i) {
    for (int64_t k = 0; k < V; ++k) padded.nodes.type_onehot[i * V + k] = rng.uniform();
    for (int64_t k = 0; k < P; ++k) padded.nodes.slot_code[i * P + k] = 3 * rng.normal();
    for (int64_t k = 0; k < kObbDim; ++k) padded.nodes.obb[i * kObbDim + k] = 3 * rng.normal();
    for (int64_t j = 0; j < N; ++j)
      for (int64_t e = 0; e < E; ++e) {
        padded.edge_tokens[(i * N + j) * E + e] = rng.normal();
        padded.edge_tokens[(j * N + i) * E + e] = rng.normal();
      }
  }
  NoGradGuard ng;
  const VaePosterior pt = vae.encode(tight), pp = vae.encode(padded);
  CHECK(max_diff_rows(pp.mu.value(), pt.mu.value(), N, 6, 6, cfg.latent_dim) < 1e-5);
  CHECK(max_diff_rows(pp.logvar.value(), pt.logvar.value(), N, 6, 6, cfg.latent_dim) < 1e-5);
  // Decoding: garbage latents in the padding too.
  Tensor zp = Tensor::zeros({1, N, cfg.latent_dim});
  for (int64_t i = 0; i < zp.numel(); ++i) zp[i] = i < 6 * cfg.latent_dim ? pt.mu.value()[i] : 5 * rng.normal();
  const VaeLogits lt = vae.decode(pt.mu, tight.nodes), lp = vae.decode(Var(zp), padded.nodes);
  for (Category c : all_categories())
    CHECK(max_diff_pairs(lp[size_t(c)].value(), lt[size_t(c)].value(), N, 6, 6, num_values(c) + 1) < 1e-5);
  Rng r1(1), r2(1);
  CHECK(vae_loss(vae, padded, r1, false).total.value()[0] ==
        Approx(vae_loss(vae, tight, r2, false).total.value()[0]).epsilon(1e-5));
}

TEST_CASE("vae: latents scattered to stage-network slots", "[vae]") {
  VaeConfig cfg = tiny_config(bedroom().num_node_types(), 12);
  const data::Room room = hand_room();
  const RelationGraph g = hand_graph();
  VaeBatchSpec s = vae_batch_spec(cfg, bedroom(), unit_bounds());
  s.pad_to = 7;
  const VaeBatch vb = make_vae_batch({{&room, &g, {9, 3, 11, 0, 7, 5}}}, s);
  Rng rng(61);
  Var z(random_tensor({1, 7, 4}, rng), true);
  const Tensor out = latents_to_slots(z, vb, 12).value();
  REQUIRE(out.shape() == Shape({1, 12, 4}));
  const int slot_of[6] = {9, 3, 11, 0, 7, 5};
  for (int i = 0; i < 6; ++i)
    for (int l = 0; l < 4; ++l) CHECK(out[slot_of[i] * 4 + l] == z.value()[i * 4 + l]);
  for (int s2 : {1, 2, 4, 6, 8, 10})
    for (int l = 0; l < 4; ++l) CHECK(out[s2 * 4 + l] == 0.f);
  auto rep = grad_check("latents_to_slots", [&](std::vector<Var>& in) { return latents_to_slots(in[0], vb, 12); },
                        {z});
  INFO(rep.text);
  CHECK(rep.ok);
}

TEST_CASE("vae: saved state reloads to identical outputs", "[vae]") {
  VaeConfig cfg = tiny_config(bedroom().num_node_types(), 16);
  Rng rng(71), rng2(72);
  RelationVae a(cfg, rng), b(cfg, rng2);
  const VaeBatch vb = hand_batch(cfg);
  const auto dir = std::filesystem::path(CASLAYOUT_BINARY_DIR) / "test_scratch" / "relation";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "vae_state.ckpt").string();
  nn::save_module(a, path, vae_config_to_json(cfg));
  const nlohmann::json meta = nn::load_module(b, path);
  CHECK(vae_config_from_json(meta.at("config"), path).d_model == cfg.d_model);
  NoGradGuard ng;
  CHECK(max_rel_diff(b.encode(vb).mu.value(), a.encode(vb).mu.value()) == 0.0);
}

TEST_CASE("vae: dropout only in training mode; guidance gradients stay deterministic", "[vae]") {
  VaeConfig cfg = tiny_config(bedroom().num_node_types(), 16);
  cfg.dropout = 0.3;
  Rng rng(81);
  RelationVae vae(cfg, rng);
  const VaeBatch vb = hand_batch(cfg);
  NoGradGuard ng;
  CHECK_THROWS_AS(vae.encode(vb), InternalError);  // training mode, dropout, no Rng
  Rng d1(1), d2(2);
  const Tensor a = vae.encode(vb, &d1).mu.value(), b = vae.encode(vb, &d2).mu.value();
  CHECK(max_rel_diff(a, b) > 1e-3);  // different masks
  const Tensor z = random_tensor({1, vb.N, cfg.latent_dim}, rng);
  const Tensor g1 = relation_ce_latent_grad(vae, z, vb), g2 = relation_ce_latent_grad(vae, z, vb);
  CHECK(max_rel_diff(g1, g2) == 0.0);
  CHECK(vae.training());  // mode restored
  vae.eval();
  const Tensor e1 = vae.encode(vb).mu.value(), e2 = vae.encode(vb, &d1).mu.value();
  CHECK(max_rel_diff(e1, e2) == 0.0);
}
