// The relation VAE learns: on one small batch of real bedroom graphs (the embedded
// samples, sparse extraction) the relation cross-entropy falls by at least 90%.
#include <catch2/catch.hpp>

#include "core/timer.h"
#include "data/room_loader.h"
#include "nn/adamw.h"
#include "nn/param_buffer.h"
#include "relation/extract.h"
#include "relation/vae_loss.h"
#include "relation/vae_model.h"

using namespace caslayout;
using namespace caslayout::relation;

TEST_CASE("vae overfits one small batch of real bedroom graphs", "[vae][slow]") {
  data::LoadOptions lo;
  lo.room_type = "bedroom";
  const auto rooms = data::load_rooms(std::string(CASLAYOUT_SOURCE_DIR) + "/samples/ssr3dfront/bedroom", lo);
  REQUIRE(rooms.size() >= 8);
  const RelationExtractor ex(
      load_relation_config(std::string(CASLAYOUT_SOURCE_DIR) + "/configs/relations/bedroom.json"));
  const data::Vocab& vocab = data::builtin_vocab("bedroom");

  // Eight rooms with at least three furniture edges each (not trivial graphs).
  std::vector<RelationGraph> graphs;
  std::vector<const data::Room*> used;
  for (const auto& r : rooms) {
    if (graphs.size() == 8) break;
    RelationGraph g = ex.extract(r, GraphKind::Sparse);
    int furniture_edges = 0;
    for (const auto& e : g.edges) furniture_edges += e.cat != Category::ArchDistance;
    if (furniture_edges < 3 || g.nodes.size() > 24) continue;
    graphs.push_back(std::move(g));
    used.push_back(&r);
  }
  REQUIRE(graphs.size() == 8);

  VaeConfig cfg;
  cfg.vocab_size = vocab.num_node_types();
  cfg.n_max = 32;
  cfg.d_model = 32;
  cfg.heads = 2;
  cfg.enc_blocks = 2;
  cfg.dec_blocks = 1;
  cfg.ffn_hidden = 64;
  cfg.slot_code_dim = 16;
  Rng rng(7);
  RelationVae vae(cfg, rng);
  data::Bounds bounds;
  bounds.ground = 6, bounds.z_lo = 0, bounds.z_hi = 3, bounds.size_hi = {3, 0.01, 1.6};
  std::vector<VaeRoom> in;
  for (size_t k = 0; k < graphs.size(); ++k) in.push_back({used[k], &graphs[k], {}});
  const VaeBatch vb = make_vae_batch(in, vae_batch_spec(cfg, vocab, bounds));

  nn::ParamBuffer params(vae.named_parameters());
  nn::AdamWConfig oc;
  oc.lr = 3e-3;
  oc.weight_decay = 0;
  nn::AdamW opt(params, oc);
  double first = 0, last = 0;
  for (int step = 0; step < 150; ++step) {
    params.zero_grad();
    VaeLossTerms t = vae_loss(vae, vb, rng, true);
    if (step == 0) first = t.rel_ce.value()[0];
    last = t.rel_ce.value()[0];
    t.total.backward();
    opt.step();
  }
  INFO("relation CE " << first << " -> " << last);
  CHECK(last < 0.1 * first);
  NoGradGuard ng;
  const VaeAccuracy acc = relation_accuracy(vae.decode(vae.encode(vb).mu, vb.nodes), vb);
  INFO("accuracy " << acc.overall() << ", on edges " << acc.edge_overall());
  CHECK(acc.overall() > 0.97);
}
