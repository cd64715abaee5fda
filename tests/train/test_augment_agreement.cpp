// Augmented training rooms still agree with their own floor mask (issue #21: a
// quarter-turned or mirrored room with its mask, walls and objects in agreement).
// The batch carries the objects and walls as scaled numbers and the floor as a 64²
// image; a mismatch of conventions between the two (an axis flipped in the raster,
// a yaw turned the wrong way, a wall's inner side lost by the mirror) would teach
// the box stage rooms whose furniture stands outside the drawn floor. For every
// bundled training room, every quarter turn and the mirror image, this counts
// the furniture centres on floor pixels and the walls whose inner side is floor and
// outer side is not; each count must be the unturned room's.
#include <catch2/catch.hpp>
#include <cmath>
#include <map>

#include "data/layout.h"
#include "data/layout_penalty.h"
#include "train/train_data.h"
#include "train_test_util.h"

using namespace caslayout;
using namespace caslayout::train;

namespace {

struct Agreement {
  int objects_on_floor = 0, objects = 0;
  int walls_facing_floor = 0, walls = 0;
  bool operator==(const Agreement& o) const {
    return objects_on_floor == o.objects_on_floor && objects == o.objects &&
           walls_facing_floor == o.walls_facing_floor && walls == o.walls;
  }
};

// Room b of the batch, read back from its slots and its mask.
Agreement agreement(const TrainBatch& tb, const TrainData& data, int64_t b) {
  const data::NodeBatch& nb = tb.nodes;
  const auto& spec = data.spec();
  const int M = nb.M;
  const double ext = spec.mask_extent;
  auto floor_at = [&](double x, double y) {
    const int col = static_cast<int>(std::floor((x + ext) / (2 * ext) * M));
    const int row = static_cast<int>(std::floor((y + ext) / (2 * ext) * M));
    if (col < 0 || row < 0 || col >= M || row >= M) return -1;  // outside the mask window
    return nb.floor_mask[static_cast<size_t>((b * M + row) * M + col)] > 0.5f ? 1 : 0;
  };
  Agreement a;
  const int wall_type = data.vocab().element_type(data::ElementKind::Wall);
  for (int64_t n = 0; n < nb.N; ++n) {
    const size_t s = static_cast<size_t>(b * nb.N + n);
    if (nb.slot_mask[s] < 0.5f) continue;
    const bool element = nb.element_mask[s] > 0.5f;
    std::array<float, 3> t{nb.translation[s * 3], nb.translation[s * 3 + 1], nb.translation[s * 3 + 2]};
    std::array<float, 3> z{nb.size[s * 3], nb.size[s * 3 + 1], nb.size[s * 3 + 2]};
    data::Obb o;
    (element ? data.normalizer().elements : data.normalizer().furniture).unscale(t, z, &o);
    o.theta = std::atan2(nb.rotation[s * 2 + 1], nb.rotation[s * 2]);
    if (!element) {
      ++a.objects;
      a.objects_on_floor += floor_at(o.cx, o.cy) == 1;
    } else if (nb.type_index[s] == wall_type) {
      const auto f = o.axis_y();  // a wall's front points into the room
      const int in = floor_at(o.cx + 0.2 * f[0], o.cy + 0.2 * f[1]), out = floor_at(o.cx - 0.2 * f[0], o.cy - 0.2 * f[1]);
      if (in < 0 || out < 0) continue;
      ++a.walls;
      a.walls_facing_floor += in == 1 && out == 0;
    }
  }
  return a;
}

// Quarter turns and slot permutation on; every wall present, always a floor plan,
// no completion (so every object is predicted and every room has its polygon).
TrainConfig turned_rooms_config() {
  TrainConfig cfg = testing::tiny_config();
  cfg.augment = true;
  cfg.augmentations.rotate_90 = true;
  cfg.augmentations.permute_slots = true;
  cfg.augmentations.p_mask_elements = 0;
  cfg.augmentations.p_no_floor_plan = 0;
  cfg.augmentations.p_completion = 0;
  cfg.augmentations_overridden = true;
  return cfg;
}

}  // namespace

TEST_CASE("augmentation: quarter-turned and mirrored rooms keep objects and walls where their mask is",
          "[train][augment]") {
  TrainConfig cfg = turned_rooms_config();
  cfg.p_mirror = 0;
  TrainData plain(cfg, cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr);
  cfg.p_mirror = 1;
  TrainData mirrored(cfg, cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr);
  const size_t n = plain.num_rooms(Split::Train);
  REQUIRE(n > 20);
  std::vector<size_t> ids(n);
  for (size_t i = 0; i < n; ++i) ids[i] = i;

  // The unturned rooms: rotation_k 0 for some seed, room by room.
  std::map<size_t, Agreement> ref;
  int64_t objects = 0, on_floor = 0, walls = 0, facing = 0;
  std::map<std::pair<bool, int>, int> seen;  // (mirrored, k) -> rooms compared
  for (uint64_t seed = 1; seed <= 24; ++seed)
    for (bool mirror : {false, true}) {
      const TrainData& d = mirror ? mirrored : plain;
      const TrainBatch tb = d.make(Split::Train, ids, seed);
      for (size_t b = 0; b < n; ++b) {
        const int k = tb.nodes.rotation_k[b];
        const Agreement a = agreement(tb, d, static_cast<int64_t>(b));
        if (!mirror && k == 0 && !ref.count(b)) {
          ref[b] = a;
          objects += a.objects, on_floor += a.objects_on_floor, walls += a.walls, facing += a.walls_facing_floor;
        }
      }
    }
  REQUIRE(ref.size() == n);
  // The unturned rooms themselves: furniture on the floor, walls with the floor on their inner side.
  CHECK(on_floor > 0.9 * objects);
  CHECK(facing > 0.8 * walls);
  for (uint64_t seed = 1; seed <= 24; ++seed)
    for (bool mirror : {false, true}) {
      const TrainData& d = mirror ? mirrored : plain;
      const TrainBatch tb = d.make(Split::Train, ids, seed);
      for (size_t b = 0; b < n; ++b) {
        const int k = tb.nodes.rotation_k[b];
        INFO("room " << tb.nodes.uids[b] << ", quarter turns " << k << (mirror ? ", mirrored" : ""));
        const Agreement a = agreement(tb, d, static_cast<int64_t>(b));
        CHECK(a.objects == ref[b].objects);
        CHECK(a.walls == ref[b].walls);
        // Pixel centres map onto pixel centres under quarter turns and the mirror of a centred
        // grid, so only a point exactly on a polygon edge may fall either way.
        CHECK(std::abs(a.objects_on_floor - ref[b].objects_on_floor) <= 1);
        CHECK(std::abs(a.walls_facing_floor - ref[b].walls_facing_floor) <= 1);
        ++seen[{mirror, k}];
      }
    }
  for (bool mirror : {false, true})
    for (int k = 0; k < 4; ++k) {
      INFO("mirrored " << mirror << ", quarter turns " << k);
      CHECK(seen[{mirror, k}] > 0);
    }
}

TEST_CASE("augmentation: the batch's floor polygon turns with its furniture (what the geometric losses read)",
          "[train][augment][layout_penalty]") {
  TrainConfig cfg = turned_rooms_config();
  for (double p_mirror : {0.0, 1.0}) {
    cfg.p_mirror = p_mirror;
    TrainData d(cfg, cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr);
    const size_t n = d.num_rooms(Split::Train);
    std::vector<size_t> ids(n);
    for (size_t i = 0; i < n; ++i) ids[i] = i;
    std::vector<double> totals;
    for (uint64_t seed = 1; seed <= 6; ++seed) {
      const data::NodeBatch& nb = d.make(Split::Train, ids, seed).nodes;
      data::LayoutPenaltyBatch pb = data::make_layout_penalty_batch(nb, d.normalizer().furniture,
                                                                    std::vector<double>(n, 1.0));
      pb.hinge_on_truth = false;  // the real furniture's own overshoot, not an excess over it
      std::vector<float> x0(static_cast<size_t>(nb.B) * nb.N * 5);
      for (size_t s = 0; s < static_cast<size_t>(nb.B) * nb.N; ++s) {
        for (int q = 0; q < 3; ++q) x0[s * 5 + q] = nb.translation[s * 3 + q];
        for (int q = 0; q < 2; ++q) x0[s * 5 + 3 + q] = nb.rotation[s * 2 + q];
      }
      totals.push_back(data::floor_penalty(pb, x0.data(), 5, 0, 3, nullptr));
    }
    INFO("mirror " << p_mirror << ": mean corner outside distance " << totals[0] << " m");
    // Real furniture stands on its floor: a flipped axis or a polygon left unturned would
    // put corners metres outside.
    CHECK(totals[0] < 0.05);
    // Quarter turns and the mirror move polygon and furniture together: the same overshoot
    // for every draw of turns.
    for (double t : totals) CHECK(t == Approx(totals[0]).epsilon(1e-4).margin(1e-6));
  }
}
