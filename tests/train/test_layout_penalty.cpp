// The layout penalties (data/layout_penalty.h) and their training ops
// (train/layout_penalty.h): values on hand-made
// rooms, the hinge against the real layout, kept objects, and finite-difference
// gradients through translation and rotation.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/grad_check.h"
#include "train/layout_penalty.h"

using namespace caslayout;
using namespace caslayout::train;

namespace {

constexpr int kW = 5;  // x0 channels: translation (3), rotation (2), as the box stage's noised block

// A batch of `rooms` rooms, each a 4 m × 4 m square floor centred at 0, with N slots
// of furniture given as (X, Y, Z, θ, hx, hy, hz) in metres. ground = 4 m, Z in [0, 2].
struct Scene {
  data::LayoutPenaltyBatch pb;
  Tensor x0;  // the "predicted" layout, initially the truth

  Scene(int rooms, const std::vector<std::array<double, 7>>& boxes) {
    const int N = static_cast<int>(boxes.size());
    pb.B = rooms, pb.N = N, pb.ground = 4, pb.z_lo = 0, pb.z_hi = 2;
    pb.truth.assign(static_cast<size_t>(rooms * N * 8), 0);
    pb.furniture.assign(static_cast<size_t>(rooms * N), 1);
    pb.free.assign(static_cast<size_t>(rooms * N), 1);
    pb.weight.assign(static_cast<size_t>(rooms), 1.0);
    pb.floors.assign(static_cast<size_t>(rooms), data::Polygon{{-2, -2}, {2, -2}, {2, 2}, {-2, 2}});
    pb.divisor = rooms * N;
    x0 = Tensor::zeros({rooms, N, kW});
    for (int b = 0; b < rooms; ++b)
      for (int i = 0; i < N; ++i) set(b, i, boxes[static_cast<size_t>(i)], true);
  }
  // Sets slot (b, i): the prediction, and the truth too when `truth`.
  void set(int b, int i, const std::array<double, 7>& o, bool truth) {
    const size_t s = static_cast<size_t>(b * pb.N + i);
    float* v = x0.data() + s * kW;
    v[0] = static_cast<float>(o[0] / 4), v[1] = static_cast<float>(o[1] / 4), v[2] = static_cast<float>(o[2] - 1);
    v[3] = static_cast<float>(std::cos(o[3])), v[4] = static_cast<float>(std::sin(o[3]));
    if (!truth) return;
    double* t = &pb.truth[s * 8];
    t[0] = o[0], t[1] = o[1], t[2] = o[2], t[3] = std::cos(o[3]), t[4] = std::sin(o[3]);
    t[5] = o[4], t[6] = o[5], t[7] = o[6];
  }
};

// A unit (cos, sin) is read as a direction of length k (layout_penalty.h).
const double k = 1 / std::sqrt(1 + data::kLayoutRotationEps);

double floor_of(const Scene& s) { return floor_penalty(Var(s.x0), 0, 3, s.pb).value()[0]; }
double overlap_of(const Scene& s) { return overlap_penalty(Var(s.x0), 0, 3, s.pb).value()[0]; }
double wall_of(const Scene& s) { return wall_penalty(Var(s.x0), 0, 3, s.pb).value()[0]; }

}  // namespace

TEST_CASE("layout penalty: zero on the real layout, the excess distance through a wall", "[train][layout_penalty]") {
  Scene s(1, {{{1.5, 0, 0.5, 0, 0.4, 0.3, 0.5}}, {{-1.0, 1.0, 0.5, 0.3, 0.3, 0.3, 0.5}}});
  CHECK(floor_of(s) == 0);
  CHECK(overlap_of(s) == 0);
  // Predicted 0.5 m further in +X: its two +X corners are 0.4 m outside (2.0 + 0.4 − 2), the other
  // two inside, as are all of the truth's: (0.4 + 0.4) / 4, divided by the 2 predicted objects.
  s.set(0, 0, {2.0, 0, 0.5, 0, 0.4, 0.3, 0.5}, false);
  CHECK(floor_of(s) == Approx(2 * 0.4 * k / 4 / 2).epsilon(1e-6));
  // Turned a quarter: local x runs along −Y then, extents 0.3 in X: corners at X = 2.3 again.
  s.set(0, 0, {2.0, 0, 0.5, M_PI / 2, 0.4, 0.3, 0.5}, false);
  CHECK(floor_of(s) == Approx(2 * 0.3 * k / 4 / 2).epsilon(1e-5));
}

TEST_CASE("layout penalty: only the excess over the real room's own overshoot counts", "[train][layout_penalty]") {
  // The real object already pokes 0.1 m through the wall (as rasterised data do).
  Scene s(1, {{{1.7, 0, 0.5, 0, 0.4, 0.3, 0.5}}});
  s.set(0, 0, {1.75, 0, 0.5, 0, 0.4, 0.3, 0.5}, false);
  CHECK(floor_of(s) == Approx(2 * (1.75 + 0.4 * k - 2.1) / 4).epsilon(1e-5));
  s.set(0, 0, {1.6, 0, 0.5, 0, 0.4, 0.3, 0.5}, false);  // less than the truth: no charge
  CHECK(floor_of(s) == 0);
  // Without the hinge (sampling guidance: no real room), all of the overshoot counts.
  s.pb.hinge_on_truth = false;
  s.set(0, 0, {1.75, 0, 0.5, 0, 0.4, 0.3, 0.5}, false);
  CHECK(floor_of(s) == Approx(2 * (1.75 + 0.4 * k - 2) / 4).epsilon(1e-5));
  std::vector<float> g(static_cast<size_t>(kW), 0.f);
  const double v = data::floor_penalty(s.pb, s.x0.data(), kW, 0, 3, g.data(), 2.0);
  CHECK(v == Approx(floor_of(s)));
  CHECK(g[0] == Approx(2.0 * 2 * 0.25 * 4).epsilon(1e-4));  // two corners, 1/4 each, ×ground 4, ×scale 2
}

TEST_CASE("layout penalty: penetration depths over the smaller box, beyond the real overlap",
          "[train][layout_penalty]") {
  Scene s(1, {{{0, 0, 0.5, 0, 0.5, 0.5, 0.5}}, {{1.5, 0, 0.5, 0, 0.25, 0.25, 0.25}}});
  CHECK(overlap_of(s) == 0);
  // Half way out in X, a little higher: depths 0.5 + 0.25 − |d| = 0.25 in X, 0.75 in Y, 0.7 in Z,
  // over the small box's volume 0.125; two predicted objects.
  s.set(0, 1, {0.5, 0, 0.55, 0, 0.25, 0.25, 0.25}, false);
  CHECK(overlap_of(s) == Approx((0.75 * k - 0.5) * 0.75 * k * 0.7 / 0.125 / 2).epsilon(1e-5));
  // Moved inside the big one: the depths are not capped at its width, so it still has a way out.
  s.set(0, 1, {0.1, 0, 0.5, 0, 0.25, 0.25, 0.25}, false);
  const double inside = (0.75 * k - 0.1) * 0.75 * k * 0.75 / 0.125;
  CHECK(overlap_of(s) == Approx(inside / 2).epsilon(1e-5));
  // A pendant lamp above it: no height overlap, nothing charged.
  s.set(0, 1, {0.1, 0, 1.5, 0, 0.25, 0.25, 0.25}, false);
  CHECK(overlap_of(s) == 0);
  // When the real pair overlaps as much (a nightstand against the bed), nothing either.
  s.set(0, 1, {0.1, 0, 0.5, 0, 0.25, 0.25, 0.25}, true);
  CHECK(overlap_of(s) == 0);
}

TEST_CASE("layout penalty: a corner at a wall in the real room is held at its distance, from either side",
          "[train][layout_penalty]") {
  // A wardrobe with its back (+X side) 2 cm from the +X wall, and a table in the middle.
  Scene s(1, {{{2.0 - 0.02 - 0.3, 0.5, 0.5, 0, 0.3, 0.6, 1.0}}, {{-0.5, 0, 0.4, 0, 0.5, 0.5, 0.4}}});
  CHECK(wall_of(s) == Approx(0).margin(1e-4));  // float x0, footprints 0.005 % small
  // 20 cm off the wall: its two back corners (the ones within 15 cm of it in the real room) each
  // 0.2 m further in; the front corners and the table are not at a wall. (0.2 + 0.2) / 4 over 2 objects.
  s.set(0, 0, {2.0 - 0.22 - 0.3, 0.5, 0.5, 0, 0.3, 0.6, 1.0}, false);
  CHECK(wall_of(s) == Approx(2 * 0.2 / 4 / 2).epsilon(1e-4));
  // 10 cm through it: the same corners 0.12 m out against 0.02 m in.
  s.set(0, 0, {2.0 + 0.10 - 0.3, 0.5, 0.5, 0, 0.3, 0.6, 1.0}, false);
  CHECK(wall_of(s) == Approx(2 * 0.12 / 4 / 2).epsilon(1e-3));
  // The table moved anywhere inside costs nothing: no corner of it stands at a wall.
  s.set(0, 0, {2.0 - 0.02 - 0.3, 0.5, 0.5, 0, 0.3, 0.6, 1.0}, false);
  s.set(0, 1, {0.5, -0.5, 0.4, 0.7, 0.5, 0.5, 0.4}, false);
  CHECK(wall_of(s) == Approx(0).margin(1e-4));
  // Kept objects and rooms without a floor plan get no term; it needs the real layout.
  s.set(0, 0, {2.0 - 0.22 - 0.3, 0.5, 0.5, 0, 0.3, 0.6, 1.0}, false);
  s.pb.free[0] = 0;
  CHECK(wall_of(s) == 0);
  s.pb.free[0] = 1;
  s.pb.floors[0].clear();
  CHECK(wall_of(s) == 0);
  s.pb.floors[0] = data::Polygon{{-2, -2}, {2, -2}, {2, 2}, {-2, 2}};
  s.pb.hinge_on_truth = false;
  CHECK_THROWS(wall_of(s));
}

TEST_CASE("layout penalty: room weights, kept objects and rooms without a floor plan", "[train][layout_penalty]") {
  Scene s(2, {{{0, 0, 0.5, 0, 0.5, 0.5, 0.5}}, {{1.5, 0, 0.5, 0, 0.25, 0.25, 0.25}}});
  s.set(0, 1, {0.1, 0, 0.5, 0, 0.25, 0.25, 0.25}, false);
  s.set(1, 1, {0.1, 0, 0.5, 0, 0.25, 0.25, 0.25}, false);
  s.pb.weight = {1.0, 0.25};
  CHECK(overlap_of(s) == Approx((0.75 * k - 0.1) * 0.75 * k * 0.75 / 0.125 * (1.0 + 0.25) / 4).epsilon(1e-5));
  // Room 0's big box kept (its pose given): only the small one gets a gradient.
  s.pb.free[0] = 0;
  s.pb.divisor = 3;
  Var x(s.x0, true);
  overlap_penalty(x, 0, 3, s.pb).backward();
  for (int c = 0; c < kW; ++c) CHECK(x.grad()[c] == 0);
  CHECK(x.grad()[kW] != 0);  // slot 1 of room 0, X
  // No floor polygon: no floor term for that room.
  s.set(1, 0, {2.5, 0, 0.5, 0, 0.5, 0.5, 0.5}, false);
  const double with_floor = floor_of(s);
  CHECK(with_floor > 0);
  s.pb.floors[1].clear();
  CHECK(floor_of(s) == 0);
}

TEST_CASE("layout penalty: finite-difference gradients", "[train][layout_penalty][grad]") {
  // Several objects partly through the walls and into each other, at generic angles
  // (no corner exactly on a hinge), in two rooms, one of them L-shaped.
  Scene s(2, {{{1.7, 0.2, 0.5, 0.4, 0.5, 0.3, 0.5}},
              {{1.2, 0.5, 0.6, -0.7, 0.4, 0.35, 0.4}},
              {{-1.6, -1.5, 0.3, 2.1, 0.6, 0.3, 0.3}},
              {{-1.2, -1.2, 0.5, 1.3, 0.3, 0.2, 0.45}}});
  s.pb.floors[1] = {{-2, -2}, {2, -2}, {2, 0.3}, {0.4, 0.3}, {0.4, 2}, {-2, 2}};
  for (int b = 0; b < 2; ++b) {
    s.set(b, 0, {1.95, 0.1, 0.55, 0.5, 0.5, 0.3, 0.5}, false);
    s.set(b, 1, {1.4, 0.35, 0.5, -0.5, 0.4, 0.35, 0.4}, false);
    s.set(b, 3, {-1.4, -1.35, 0.45, 1.0, 0.3, 0.2, 0.45}, false);
  }
  // Rotations not of unit length, as x̂0's are.
  for (int b = 0; b < 2; ++b)
    for (int i = 0; i < 4; ++i) s.x0.data()[(b * 4 + i) * kW + 3] *= 1.3f;
  s.pb.weight = {0.8, 0.5};
  REQUIRE(floor_of(s) > 0);
  REQUIRE(overlap_of(s) > 0);
  REQUIRE(wall_of(s) > 0);
  GradCheckOptions opt;
  opt.eps_scale = 1e-3;
  auto pb = s.pb;
  auto f = grad_check("floor_penalty", [&](std::vector<Var>& in) { return floor_penalty(in[0], 0, 3, pb); },
                      {Var(s.x0, true)}, opt);
  CHECK(f.ok);
  INFO(f.text);
  auto o = grad_check("overlap_penalty", [&](std::vector<Var>& in) { return overlap_penalty(in[0], 0, 3, pb); },
                      {Var(s.x0, true)}, opt);
  INFO(o.text);
  CHECK(o.ok);
  auto w = grad_check("wall_penalty", [&](std::vector<Var>& in) { return wall_penalty(in[0], 0, 3, pb); },
                      {Var(s.x0, true)}, opt);
  INFO(w.text);
  CHECK(w.ok);
}
