// Normalisation and NodeBatch: slot layout, masks, augmentations, determinism.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <set>

#include "core/error.h"
#include "data/augment.h"
#include "data/batch.h"
#include "data/json_cursor.h"
#include "data/room_loader.h"
#include "tests/data/data_test_util.h"

using namespace caslayout;
using namespace caslayout::data;

namespace {
struct Fixture {
  std::vector<Room> train;
  const DataConfig& cfg = builtin_data_config("bedroom");
  Normalizer norm;
  Fixture() {
    LoadOptions o;
    o.split = "train+val";
    train = load_rooms(test::samples("ssr3dfront/bedroom"), o);
    // Rooms beyond the furniture maximum are the caller's to drop (the loader keeps them).
    train.erase(std::remove_if(train.begin(), train.end(),
                               [&](const Room& r) { return static_cast<int>(r.objects.size()) > cfg.max_furniture; }),
                train.end());
    norm = fit_normalizer(train, "bedroom samples train+val");
  }
};
}  // namespace

TEST_CASE("normalizer: isotropic ground bounds survive every quarter turn", "[data][batch]") {
  Fixture f;
  REQUIRE(f.train.size() > 50);
  const Bounds& b = f.norm.furniture;
  double max_abs = 0;
  for (const auto& r : f.train)
    for (const auto& o : r.objects) max_abs = std::max({max_abs, std::fabs(o.obb.cx), std::fabs(o.obb.cy)});
  CHECK(b.ground == max_abs);
  for (const auto& r : f.train)
    for (int k = 0; k < 4; ++k)
      for (const auto& o : rotate_room(r, k).objects) {
        auto t = b.scale_translation(o.obb);
        // Rotated positions stay inside [-1, 1] without clipping: |t| <= 1 exactly from the data.
        CHECK(std::fabs(o.obb.cx / b.ground) <= 1.0 + 1e-12);
        CHECK(std::fabs(o.obb.cy / b.ground) <= 1.0 + 1e-12);
        Obb back;
        b.unscale(t, b.scale_size(o.obb), &back);
        CHECK(back.cx == Approx(o.obb.cx).margin(1e-5));
        CHECK(back.hz == Approx(o.obb.hz).margin(1e-5));
      }
  // Round trip through the checkpoint JSON.
  Normalizer n2 = normalizer_from_json(JsonCursor::parse(normalizer_to_json(f.norm).dump(), "norm.json"));
  CHECK(n2.furniture.ground == f.norm.furniture.ground);
  CHECK(n2.elements.size_hi == f.norm.elements.size_hi);
}

TEST_CASE("a batch holds elements, furniture and None in n_max slots", "[data][batch]") {
  Fixture f;
  BatchSpec spec = make_batch_spec(f.cfg, f.norm, f.train);
  CHECK(spec.m_max == derive_m_max(f.train, 99.5));
  CHECK(spec.n_max() == 12 + spec.m_max);
  std::vector<const Room*> rooms;
  for (size_t i = 0; i < 8; ++i) rooms.push_back(&f.train[i]);
  std::mt19937_64 rng(7);
  BatchReport rep;
  NodeBatch nb = make_batch(rooms, spec, rng, &rep);
  const Vocab& v = f.cfg.vocab;
  REQUIRE(nb.B == 8);
  CHECK(nb.V == 25);
  CHECK(nb.M == 64);
  for (int b = 0; b < nb.B; ++b) {
    const Room& r = *rooms[b];
    int n_el = 0, n_fu = 0, n_none = 0;
    for (int s = 0; s < nb.N; ++s) {
      size_t k = static_cast<size_t>(b) * nb.N + s;
      int t = nb.type_index[k];
      float sum = 0;
      for (int c = 0; c < nb.V; ++c) sum += nb.type_onehot[k * nb.V + c];
      CHECK(sum == 1.f);
      CHECK(nb.type_onehot[k * nb.V + t] == 1.f);
      if (t == v.none_type()) {
        ++n_none;
        CHECK(nb.slot_mask[k] == 0.f);
        CHECK(nb.translation[k * 3] == 0.f);
      } else if (t >= v.num_classes()) {
        ++n_el;
        CHECK(nb.element_mask[k] == 1.f);
        CHECK(nb.furniture_mask[k] == 0.f);
      } else {
        ++n_fu;
        CHECK(nb.furniture_mask[k] == 1.f);
        float c = nb.rotation[k * 2], s2 = nb.rotation[k * 2 + 1];
        CHECK(c * c + s2 * s2 == Approx(1.0f));
      }
    }
    CHECK(n_fu == static_cast<int>(r.objects.size()));
    CHECK(n_el == std::min<int>(static_cast<int>(r.elements.size()), spec.m_max));
    CHECK(n_none == nb.N - n_fu - n_el);
    // The floor mask is the 64x64 resize of the 256 raster: some floor, not all.
    double on = 0;
    for (int p = 0; p < 64 * 64; ++p) on += nb.floor_mask[static_cast<size_t>(b) * 4096 + p];
    CHECK(on > 100);
    CHECK(on < 4096);
  }
  // Without augmentation the order is elements, furniture, None.
  CHECK(nb.type_index[0] == v.element_type(ElementKind::Wall));
}

TEST_CASE("augmentations are seeded and do what they say", "[data][batch]") {
  Fixture f;
  BatchSpec spec = make_batch_spec(f.cfg, f.norm, f.train);
  spec.augment = true;
  std::vector<const Room*> rooms;
  for (size_t i = 0; i < 64; ++i) rooms.push_back(&f.train[i % f.train.size()]);
  std::mt19937_64 a(42), b(42), c(43);
  NodeBatch x = make_batch(rooms, spec, a), y = make_batch(rooms, spec, b), z = make_batch(rooms, spec, c);
  CHECK(x.type_index == y.type_index);
  CHECK(x.translation == y.translation);
  CHECK(x.type_index != z.type_index);
  std::set<int> ks(x.rotation_k.begin(), x.rotation_k.end());
  CHECK(ks.size() == 4);
  int no_plan = 0;
  for (int r = 0; r < x.B; ++r) {
    if (x.has_floor_plan[r] != 0.f) continue;
    ++no_plan;
    // No floor plan: every element is None and the mask is all ones.
    for (int s = 0; s < x.N; ++s) CHECK(x.element_mask[static_cast<size_t>(r) * x.N + s] == 0.f);
    for (int p = 0; p < x.M * x.M; ++p) CHECK(x.floor_mask[static_cast<size_t>(r) * x.M * x.M + p] == 1.f);
  }
  CHECK(no_plan > 0);
  CHECK(no_plan < x.B);
  float known = 0;
  for (float k : x.known_mask) known += k;
  CHECK(known > 0);
  // A 13-object room exceeds max_furniture = 12: the message names the limit.
  Room big = f.train[0];
  while (big.objects.size() < 13) big.objects.push_back(big.objects[0]);
  std::vector<const Room*> one = {&big};
  CHECK_THROWS_WITH(make_batch(one, spec, a), Catch::Contains("furniture maximum 12"));
  // Seeded epoch order covers every room once.
  auto batches = epoch_batches(10, 4, 1, 0);
  REQUIRE(batches.size() == 3);
  std::set<size_t> seen;
  for (const auto& bt : batches) seen.insert(bt.begin(), bt.end());
  CHECK(seen.size() == 10);
  CHECK(epoch_batches(10, 4, 1, 0) == batches);
  CHECK(epoch_batches(10, 4, 1, 1) != batches);
}
