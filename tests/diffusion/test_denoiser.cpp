// The stage denoiser: permutation equivariance, masking, cached contexts, an FD
// gradient check of a tiny full network, and config -> network -> checkpoint ->
// network identity, for every stage spec.
#include <catch2/catch.hpp>
#include <cstdio>

#include "core/checkpoint_io.h"
#include "core/error.h"
#include "core/grad_check.h"
#include "diffusion/denoiser.h"

using namespace caslayout;
using namespace caslayout::diffusion;

namespace {

DenoiserConfig tiny_config() {
  DenoiserConfig c;
  c.vocab_size = 7;
  c.n_max = 5;
  c.d_model = 16;
  c.heads = 2;
  c.blocks = 2;
  c.ffn_hidden = 24;
  c.t_dim = 8;
  c.dropout = 0.0;
  c.enc_category = 8, c.enc_box = 8, c.enc_feat = 8, c.enc_rel = 8;
  c.floor_resolution = 8, c.floor_patch = 4;
  return c;
}

DenoiserInput random_input(const StageSpec& spec, const DenoiserConfig& c, int64_t B, Rng& rng) {
  DenoiserInput in;
  for (int i = 0; i < kNumFields; ++i) {
    Field f = static_cast<Field>(i);
    if (!spec.encoded.has(f)) continue;
    in.field(f) = Var(random_tensor({B, c.n_max, field_width(f, c.vocab_size)}, rng));
  }
  in.slot_mask = Tensor::full({B, c.n_max}, 1.f);
  in.t = Tensor({B});
  for (int64_t b = 0; b < B; ++b) in.t[b] = 0.1f + 0.8f * rng.uniform();
  in.floor_mask = Tensor({B, c.floor_resolution, c.floor_resolution});
  for (int64_t i = 0; i < in.floor_mask.numel(); ++i) in.floor_mask[i] = rng.uniform() < 0.6f ? 1.f : 0.f;
  return in;
}

// Slot permutation of every (B, N, w) field and the slot mask.
DenoiserInput permuted(const DenoiserInput& in, const std::vector<int64_t>& perm) {
  DenoiserInput out = in;
  auto perm_t = [&](const Tensor& t) {
    Tensor r(t.shape());
    const int64_t B = t.size(0), N = t.size(1), w = t.numel() / (B * N);
    for (int64_t b = 0; b < B; ++b)
      for (int64_t n = 0; n < N; ++n)
        std::copy(t.data() + (b * N + perm[n]) * w, t.data() + (b * N + perm[n] + 1) * w, r.data() + (b * N + n) * w);
    return r;
  };
  for (auto& f : out.fields)
    if (f.defined()) f = Var(perm_t(f.value()));
  out.slot_mask = perm_t(in.slot_mask);
  return out;
}

}  // namespace

TEST_CASE("denoiser: permutation equivariance over slots without the slot code", "[denoiser]") {
  for (StageId id : all_stages()) {
    DenoiserConfig c = tiny_config();
    c.slot_code = false;
    Rng rng(1);
    StageDenoiser net(stage_spec(id), c, rng);
    net.eval();
    NoGradGuard ng;
    DenoiserInput in = random_input(net.spec(), c, 2, rng);
    std::vector<int64_t> perm{3, 0, 4, 1, 2};
    DenoiserOutput a = net.forward(in), b = net.forward(permuted(in, perm));
    for (int64_t bb = 0; bb < 2; ++bb)
      for (int64_t n = 0; n < c.n_max; ++n)
        for (int64_t k = 0; k < a.eps.size(2); ++k) {
          INFO(stage_name(id) << " slot " << n);
          REQUIRE(b.eps.value().at({bb, n, k}) == Approx(a.eps.value().at({bb, perm[n], k})).margin(1e-5));
        }
    // With the slot code the same permutation changes the outputs (the code is in use).
    DenoiserConfig c2 = tiny_config();
    Rng rng2(1);
    StageDenoiser net2(stage_spec(id), c2, rng2);
    net2.eval();
    DenoiserOutput a2 = net2.forward(in), b2 = net2.forward(permuted(in, perm));
    REQUIRE(std::fabs(b2.eps.value().at({0, 0, 0}) - a2.eps.value().at({0, perm[0], 0})) > 1e-6);
  }
}

TEST_CASE("denoiser: masked slots do not influence the others", "[denoiser]") {
  for (StageId id : all_stages()) {
    DenoiserConfig c = tiny_config();
    Rng rng(2);
    StageDenoiser net(stage_spec(id), c, rng);
    net.eval();
    NoGradGuard ng;
    DenoiserInput in = random_input(net.spec(), c, 1, rng);
    in.slot_mask[4] = 0.f;  // slot 4 is padding
    DenoiserOutput a = net.forward(in);
    DenoiserInput in2 = in;
    for (auto& f : in2.fields)
      if (f.defined()) {
        Tensor t = f.value().clone();
        const int64_t w = t.size(2);
        for (int64_t k = 0; k < w; ++k) t[4 * w + k] = 5.f + k;  // change only the masked slot
        f = Var(t);
      }
    DenoiserOutput b = net.forward(in2);
    for (int64_t n = 0; n < 4; ++n)
      for (int64_t k = 0; k < a.eps.size(2); ++k) REQUIRE(b.eps.value().at({0, n, k}) == Approx(a.eps.value().at({0, n, k})).margin(1e-6));
    REQUIRE(std::fabs(b.eps.value().at({0, 4, 0}) - a.eps.value().at({0, 4, 0})) > 1e-6);
  }
}

TEST_CASE("denoiser: cached context K/V equals recomputing the context", "[denoiser]") {
  for (StageId id : all_stages()) {
    DenoiserConfig c = tiny_config();
    Rng rng(3);
    StageDenoiser net(stage_spec(id), c, rng);
    net.eval();
    NoGradGuard ng;
    DenoiserInput in = random_input(net.spec(), c, 3, rng);
    DenoiserContext ctx = net.encode_context(in, true);
    REQUIRE(ctx.kv.size() == static_cast<size_t>(c.blocks));
    Tensor a = net.forward(in).eps.value(), b = net.forward(in, &ctx).eps.value();
    REQUIRE(max_rel_diff(b, a) < 1e-6);
  }
}

TEST_CASE("denoiser: finite-difference gradients through a tiny full network", "[grad][denoiser]") {
  for (StageId id : {StageId::Property, StageId::Box}) {
    DenoiserConfig c = tiny_config();
    c.n_max = 3;
    Rng rng(4);
    StageDenoiser net(stage_spec(id), c, rng);
    DenoiserInput in = random_input(net.spec(), c, 2, rng);
    // Gradients w.r.t. a continuous input field, the relation latents (the box
    // stage reads them as tokens and as a context) and one weight deep inside.
    Field f = id == StageId::Box ? Field::RelLatent : Field::Size;
    // A deep float32 network with ~1,500 outputs: float rounding in f = Σ out·R
    // needs a larger step than a single op (central differences stay O(eps²)).
    GradCheckOptions deep;
    deep.eps_scale = 1e-2;
    Var w = net.named_parameters()[5].second;
    auto rep = grad_check(std::string("denoiser/") + stage_name(id),
                          [&](std::vector<Var>& v) {
                            DenoiserInput x = in;
                            x.field(f) = v[0];
                            DenoiserOutput o = net.forward(x);
                            return o.eps;
                          },
                          {in.field(f)}, deep);
    INFO(rep.text);
    REQUIRE(rep.ok);
    GradCheckOptions o = deep;
    o.max_elems = 64;
    auto rep_w = grad_check("denoiser weight " + net.named_parameters()[5].first,
                            [&](std::vector<Var>& v) { return net.forward(in).arch_obb; }, {w}, o);
    INFO(rep_w.text);
    REQUIRE(rep_w.ok);
  }
}

TEST_CASE("denoiser: config -> network -> checkpoint -> network gives identical outputs", "[denoiser]") {
  const std::string path = std::string(CASLAYOUT_BINARY_DIR) + "/test_denoiser_roundtrip.ckpt";
  for (StageId id : all_stages()) {
    DenoiserConfig c = tiny_config();
    Rng rng(5), rng_other(99);
    StageDenoiser a(stage_spec(id), c, rng);
    a.eval();
    CheckpointWriter w;
    a.save_state(w, "model");
    w.write(path);
    StageDenoiser b(stage_spec(id), c, rng_other);  // different init
    b.eval();
    CheckpointReader r(path);
    b.load_state(r, "model");
    NoGradGuard ng;
    Rng in_rng(6);
    DenoiserInput in = random_input(a.spec(), c, 2, in_rng);
    Tensor ya = a.forward(in).eps.value(), yb = b.forward(in).eps.value();
    REQUIRE(ya.to_vector() == yb.to_vector());  // bit-exact
  }
  std::remove(path.c_str());
}

TEST_CASE("model configs: stage widths and bad configs", "[denoiser]") {
  REQUIRE(noised_width(stage_spec(StageId::Type), 25) == 25);
  REQUIRE(noised_width(stage_spec(StageId::Property), 25) == 3 + 256);
  REQUIRE(noised_width(stage_spec(StageId::RelationLatent), 25) == 32);
  REQUIRE(noised_width(stage_spec(StageId::Box), 25) == 5);
  REQUIRE_THROWS_AS(stage_spec_by_name("boxes"), InputError);
  const std::string dir = std::string(CASLAYOUT_SOURCE_DIR) + "/configs/models/";
  ModelConfig mc = load_model_config(dir + "bedroom_cpu256.json");
  REQUIRE(mc.denoiser.d_model == 256);
  REQUIRE(mc.stages.size() == 4);
  const std::string bad = std::string(CASLAYOUT_BINARY_DIR) + "/bad_model_config.json";
  FILE* f = std::fopen(bad.c_str(), "w");
  std::fputs("{\"room_type\": \"bedroom\", \"d_modle\": 256}", f);
  std::fclose(f);
  try {
    load_model_config(bad);
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    REQUIRE(std::string(e.what()).find("d_modle") != std::string::npos);
    REQUIRE(std::string(e.what()).find("bad_model_config.json") != std::string::npos);
  }
  std::remove(bad.c_str());
}
