// Projection of S3's latents through the relation VAE (infer/latent_projection.h) on the tiny set.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/rng.h"
#include "core/var.h"
#include "infer/latent_projection.h"
#include "infer/pipeline.h"
#include "infer/tasks.h"
#include "relation/vae_model.h"
#include "tests/infer/test_pipeline_util.h"

using namespace caslayout;
using namespace caslayout::infer;

namespace {

PipelineOptions options(bool project) {
  PipelineOptions opt;
  opt.sampler = diffusion::sampler_preset("unipc");
  opt.sampler.num_steps = 6;
  opt.seed = 5;
  opt.batch = 4;
  opt.project_latents = project;
  return opt;
}

// Rearrangement scenes of the first n bundled test bedrooms with random latents on every node, as if
// S3 had run. The scenes point into `req`, whose buffer a move of the struct keeps.
struct Scenes {
  std::vector<SceneRequest> req;
  std::vector<SceneState> sc;
  std::vector<SceneState*> all() {
    std::vector<SceneState*> b;
    for (auto& s : sc) b.push_back(&s);
    return b;
  }
};

Scenes scenes_with_latents(const ModelSet& ms, size_t n) {
  TaskInput ti;
  ti.task = Task::Rearrange;
  ti.rooms = testing::sample_bedrooms("test", n);
  Scenes out;
  out.req = make_requests(ti);
  Rng rng(11);
  for (size_t k = 0; k < out.req.size(); ++k) {
    out.sc.push_back(make_scene_state(ms, out.req[k], options(true), 100 + k));
    for (Slot& s : out.sc.back().slots) {
      if (!s.occupied()) continue;
      for (float& z : s.latent) z = static_cast<float>(rng.normal_double());
      s.latent_known = true;
    }
  }
  return out;
}

}  // namespace

TEST_CASE("latent projection: each scene's latents become the encoder's means of its decoded graph", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  Scenes fx = scenes_with_latents(ms, 3);
  std::vector<SceneState>& sc = fx.sc;
  const std::vector<SceneState> before = sc;
  const auto graphs = project_generated_latents(ms, fx.all());
  REQUIRE(graphs.size() == sc.size());

  for (size_t i = 0; i < sc.size(); ++i) {
    INFO("scene " << sc[i].uid);
    const relation::RelationGraph& g = graphs[i];
    // Nodes: the furniture in slot order, then the elements.
    std::vector<int> slots;
    for (size_t n = 0; n < sc[i].slots.size(); ++n)
      if (sc[i].slots[n].kind == SlotKind::Furniture) slots.push_back(static_cast<int>(n));
    REQUIRE(g.num_furniture() == static_cast<int>(slots.size()));
    const ElementNodes en = element_nodes(sc[i]);
    slots.insert(slots.end(), en.slots.begin(), en.slots.end());
    REQUIRE(g.nodes.size() == slots.size());
    for (const auto& e : g.edges) {
      CHECK(e.subj != e.ref);
      CHECK(e.sub >= 1);
      CHECK(e.sub <= relation::num_values(e.cat));
    }
    // Encoding that graph alone gives the latents now in the slots.
    const relation::RelationGraph* gp = &g;
    const relation::VaeBatch vb = relation::make_vae_batch({{&sc[i].room, gp, slots}}, vae_spec(ms));
    NoGradGuard ng;
    const Tensor mu = ms.vae().encode(vb).mu.value();
    double worst = 0, moved = 0;
    for (size_t p = 0; p < slots.size(); ++p)
      for (int q = 0; q < diffusion::kRelLatentDims; ++q) {
        const float z = sc[i].slots[static_cast<size_t>(slots[p])].latent[static_cast<size_t>(q)];
        worst = std::max(worst, std::abs(double(z) - double(mu[static_cast<int64_t>(p) * diffusion::kRelLatentDims + q])));
        moved = std::max(moved, std::abs(double(z) - double(before[i].slots[static_cast<size_t>(slots[p])].latent[static_cast<size_t>(q)])));
      }
    CHECK(worst < 1e-4);  // one scene alone or in a batch of three: the same up to float rounding
    CHECK(moved > 0.1);   // random latents are not the encoder's
  }
}

TEST_CASE("latent projection: a scene whose latents S3 did not generate is left alone", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  Scenes fx = scenes_with_latents(ms, 2);
  std::vector<SceneState>& sc = fx.sc;
  for (Slot& s : sc[1].slots) s.latent_known = false;  // S3 has not run on this one
  std::vector<SceneState*> batch = {&sc[1]};
  const std::vector<SceneState> before = sc;
  const auto graphs = project_generated_latents(ms, batch);
  CHECK(graphs[0].nodes.empty());
  for (size_t n = 0; n < sc[1].slots.size(); ++n) CHECK(sc[1].slots[n].latent == before[1].slots[n].latent);
}

TEST_CASE("pipeline: projected latents change the box stage only", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  TaskInput ti;
  ti.rooms = testing::sample_bedrooms("test", 3);
  ti.samples_per_room = 2;
  const auto req = make_requests(ti);
  const auto a = run_pipeline(ms, req, options(false)), b = run_pipeline(ms, req, options(true));
  const auto c = run_pipeline(ms, req, options(true));
  REQUIRE(a.rooms.size() == b.rooms.size());
  int moved = 0;
  for (size_t i = 0; i < a.rooms.size(); ++i) {
    REQUIRE(a.rooms[i].objects.size() == b.rooms[i].objects.size());
    for (size_t k = 0; k < a.rooms[i].objects.size(); ++k) {
      const auto &oa = a.rooms[i].objects[k], &ob = b.rooms[i].objects[k];
      CHECK(oa.label == ob.label);  // S1 and S2 run before the projection
      CHECK(oa.obb.hx == ob.obb.hx);
      CHECK(ob.obb.cx == c.rooms[i].objects[k].obb.cx);  // deterministic
      moved += oa.obb.cx != ob.obb.cx;
    }
  }
  CHECK(moved > 0);
}
