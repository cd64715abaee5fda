// Trimmed padding: stages 2-4 evaluate the network only on the slots up to a batch's
// last real node. These tests show it is exact: the stage networks' predictions on
// the kept slots, and the cascade's outputs, equal the untrimmed ones.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "core/rng.h"
#include "core/var.h"
#include "infer/pipeline.h"
#include "infer/tasks.h"
#include "relation/relation_config.h"
#include "tests/infer/test_pipeline_util.h"

using namespace caslayout;
using namespace caslayout::infer;
using diffusion::Field;
using diffusion::StageId;

namespace {

// (B, N, w) random values; a category field gets ±1 one-hots like the pipeline's.
Tensor random_field(Field f, int64_t B, int64_t N, int vocab, Rng& rng) {
  const int w = diffusion::field_width(f, vocab);
  Tensor t = Tensor::zeros({B, N, w});
  for (int64_t s = 0; s < B * N; ++s) {
    const int64_t hot = rng.randint(w);
    for (int q = 0; q < w; ++q)
      t[s * w + q] = f == Field::Category ? (q == hot ? 1.f : -1.f) : 2.f * rng.uniform() - 1.f;
  }
  return t;
}

// The first n slots of a (B, N, ...) tensor.
Tensor first_slots(const Tensor& t, int64_t n) {
  const int64_t B = t.size(0), N = t.size(1), w = t.numel() / (B * N);
  Tensor out = t.ndim() == 3 ? Tensor::zeros({B, n, w}) : Tensor::zeros({B, n});
  for (int64_t b = 0; b < B; ++b) std::copy_n(t.data() + b * N * w, n * w, out.data() + b * n * w);
  return out;
}

}  // namespace

TEST_CASE("trimmed padding: a stage network's predictions on the kept slots equal the full forward's", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  const int V = ms.vocab().num_node_types();
  const int64_t B = 3, N = ms.n_max(), M = ms.mask_size();
  // Real nodes per scene; the trimmed batch keeps the first max(real) = 11 slots.
  const int64_t real[B] = {7, 11, 4}, Nr = 11;
  REQUIRE(Nr < N);
  NoGradGuard ng;
  for (StageId id : {StageId::Property, StageId::RelationLatent, StageId::Box}) {
    const StageModel& sm = ms.stage(id);
    INFO(sm.spec->name);
    Rng rng(17 + static_cast<uint64_t>(id));
    diffusion::DenoiserInput full;
    // Padding slots hold random values too: what the mask hides must not matter.
    for (int i = 0; i < diffusion::kNumFields; ++i)
      if (sm.spec->encoded.has(static_cast<Field>(i)))
        full.fields[static_cast<size_t>(i)] = Var(random_field(static_cast<Field>(i), B, N, V, rng));
    full.slot_mask = Tensor::zeros({B, N});
    for (int64_t b = 0; b < B; ++b)
      for (int64_t n = 0; n < real[b]; ++n) full.slot_mask[b * N + n] = 1.f;
    full.floor_mask = Tensor::zeros({B, M, M});
    for (int64_t k = 0; k < full.floor_mask.numel(); ++k) full.floor_mask[k] = rng.uniform() < 0.6f ? 1.f : 0.f;
    full.t = Tensor::zeros({B});
    for (int64_t b = 0; b < B; ++b) full.t[b] = rng.uniform();

    diffusion::DenoiserInput trimmed = full;
    for (auto& f : trimmed.fields)
      if (f.defined()) f = Var(first_slots(f.value(), Nr));
    trimmed.slot_mask = first_slots(full.slot_mask, Nr);

    const Tensor a = sm.net->forward(full, nullptr).eps.value();
    const diffusion::DenoiserContext ctx = sm.net->encode_context(trimmed, true);
    const Tensor c = sm.net->forward(trimmed, &ctx).eps.value();
    const int64_t w = sm.net->noised_width();
    REQUIRE(a.numel() == B * N * w);
    REQUIRE(c.numel() == B * Nr * w);
    double worst = 0, scale = 0;
    for (int64_t b = 0; b < B; ++b)
      for (int64_t n = 0; n < Nr; ++n)
        for (int64_t q = 0; q < w; ++q) {
          worst = std::max(worst, std::fabs(double(a[(b * N + n) * w + q]) - c[(b * Nr + n) * w + q]));
          scale = std::max(scale, std::fabs(double(a[(b * N + n) * w + q])));
        }
    CHECK(scale > 1e-3);  // the comparison is not between zeros
    CHECK(worst <= 1e-5);
    // Positional codes must stay with their slot: a batch that dropped its *first*
    // slot instead (shifting every slot down one) gives different predictions.
    diffusion::DenoiserInput shifted = trimmed;
    for (size_t i = 0; i < shifted.fields.size(); ++i)
      if (full.fields[i].defined()) {
        Tensor t = Tensor::zeros({B, Nr, full.fields[i].size(2)});
        const int64_t fw = full.fields[i].size(2);
        for (int64_t b = 0; b < B; ++b)
          std::copy_n(full.fields[i].value().data() + (b * N + 1) * fw, Nr * fw, t.data() + b * Nr * fw);
        shifted.fields[i] = Var(t);
      }
    const Tensor d = sm.net->forward(shifted, nullptr).eps.value();
    double moved = 0;
    for (int64_t b = 0; b < B; ++b)
      for (int64_t n = 0; n + 1 < Nr; ++n)
        for (int64_t q = 0; q < w; ++q)
          moved = std::max(moved, std::fabs(double(a[(b * N + n + 1) * w + q]) - d[(b * Nr + n) * w + q]));
    CHECK(moved > 1e-4);
  }
}

TEST_CASE("trimmed padding: the cascade's outputs equal the untrimmed run's", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  auto rooms = testing::sample_bedrooms("test", 5);
  // Completion runs with its relation guidance on S3 (the guided path is trimmed too).
  const relation::RelationExtractor extractor(
      relation::load_relation_config(std::string(CASLAYOUT_SOURCE_DIR) + "/configs/relations/bedroom.json"));
  for (Task task : {Task::Generate, Task::Rearrange, Task::Complete}) {
    INFO(task_name(task));
    TaskInput ti;
    ti.task = task;
    ti.rooms = rooms;
    ti.samples_per_room = 2;
    if (task == Task::Complete) ti.keep_objects = 1;
    const auto req = make_requests(ti);
    for (int batch : {1, 4}) {
      INFO("batch " << batch);
      PipelineOptions opt;
      opt.sampler = diffusion::sampler_preset("unipc");
      opt.sampler.num_steps = 6;
      opt.seed = 5;
      opt.batch = batch;
      opt.first = task_first_stage(task);
      opt.extractor = &extractor;
      PipelineResult t = run_pipeline(ms, req, opt);
      opt.trim_padding = false;
      PipelineResult u = run_pipeline(ms, req, opt);
      // Trimming happened where it can: never on S1; on stages 2-4 down to the last
      // real node (the tiny models' S1 may fill every slot, so only the given-object
      // task, rearrange, is sure to have padding to drop).
      REQUIRE(t.timings.size() == u.timings.size());
      for (size_t k = 0; k < t.timings.size(); ++k) {
        CHECK(u.timings[k].slots == u.timings[k].scenes * ms.n_max());
        if (t.timings[k].stage == StageId::Type) CHECK(t.timings[k].slots == u.timings[k].slots);
        else if (task == Task::Rearrange) CHECK(t.timings[k].slots < u.timings[k].slots);
        else CHECK(t.timings[k].slots <= u.timings[k].slots);
      }
      // ... and changed nothing beyond float rounding. Boxes are in metres (scaled
      // values times room extents of a few metres), so 1e-4 m is ~1e-5 scaled.
      REQUIRE(t.rooms.size() == u.rooms.size());
      for (size_t r = 0; r < t.rooms.size(); ++r) {
        REQUIRE(t.rooms[r].objects.size() == u.rooms[r].objects.size());
        for (size_t o = 0; o < t.rooms[r].objects.size(); ++o) {
          const auto &x = t.rooms[r].objects[o].obb, &y = u.rooms[r].objects[o].obb;
          CHECK(t.rooms[r].objects[o].label == u.rooms[r].objects[o].label);
          for (auto [p, q] : {std::pair{x.cx, y.cx}, {x.cy, y.cy}, {x.cz, y.cz}, {x.hx, y.hx}, {x.hy, y.hy},
                              {x.hz, y.hz}})
            CHECK(std::fabs(p - q) <= 1e-4);
          CHECK(std::fabs(std::remainder(x.theta - y.theta, 2 * M_PI)) <= 1e-4);
        }
      }
    }
  }
}
