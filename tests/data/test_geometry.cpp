// Floor-plan geometry, rasteriser, rotations, palette.
#include <catch2/catch.hpp>

#include <cmath>

#include "data/augment.h"
#include "data/polygon.h"
#include "data/raster.h"
#include "data/render.h"
#include "data/vocab.h"

using namespace caslayout::data;

namespace {
// An L: 4 x 3 minus the 2 x 1.5 top-right block, counter-clockwise.
Polygon ell() { return {{0, 0}, {4, 0}, {4, 1.5}, {2, 1.5}, {2, 3}, {0, 3}}; }
}  // namespace

TEST_CASE("polygon basics and problems", "[data][geometry]") {
  CHECK(signed_area(ell()) == Approx(4 * 3 - 2 * 1.5));
  Vec2 c{};
  REQUIRE(area_centroid(ell(), &c));  // the 4 x 3 block's (2, 1.5) less the cut 2 x 1.5 one's (3, 2.25)
  CHECK(c[0] == Approx((12 * 2.0 - 3 * 3.0) / 9));
  CHECK(c[1] == Approx((12 * 1.5 - 3 * 2.25) / 9));
  CHECK_FALSE(area_centroid({{0, 0}, {1, 1}, {2, 2}}, &c));
  CHECK(polygon_problem(ell()).empty());
  CHECK_THAT(polygon_problem({{0, 0}, {1, 0}}), Catch::Contains("at least 3"));
  CHECK_THAT(polygon_problem({{0, 0}, {1, 1}, {2, 2}}), Catch::Contains("zero area"));
  CHECK_THAT(polygon_problem({{0, 0}, {2, 2}, {2, 0}, {0, 2}}), Catch::Contains("self-intersecting"));
  CHECK_THAT(polygon_problem({{0, 0}, {0, 0}, {1, 0}, {0, 1}}), Catch::Contains("coincide"));
  CHECK(point_in_polygon(ell(), 1, 2.5));
  CHECK_FALSE(point_in_polygon(ell(), 3, 2.5));
}

TEST_CASE("collinear edges merge; walls point inward", "[data][geometry]") {
  Polygon p = {{0, 0}, {1, 0}, {2, 0.001}, {4, 0}, {4, 3}, {0, 3}, {0, 1.5}};
  Polygon m = merge_collinear(p, 1.0);
  CHECK(m.size() == 4);
  auto walls = walls_from_polygon(m, 2.8);
  REQUIRE(walls.size() == 4);
  for (const auto& w : walls) {
    auto v = w.obb.axis_y();
    CHECK(point_in_polygon(m, w.obb.cx + 0.05 * v[0], w.obb.cy + 0.05 * v[1]));
    CHECK_FALSE(point_in_polygon(m, w.obb.cx - 0.05 * v[0], w.obb.cy - 0.05 * v[1]));
    CHECK(w.obb.hy == 0);
    CHECK(w.obb.z_bottom() == 0);
    CHECK(w.obb.z_top() == Approx(2.8));
  }
  CHECK(walls[0].obb.hx == Approx(2.0).margin(1e-3));  // bottom edge 4 m long
}

TEST_CASE("mesh boundary: welding, T-junctions, overlaps", "[data][geometry]") {
  // Two squares side by side; the right one's left edge is split at (1, 0.5): a T-junction.
  std::vector<Vec2> v = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {1, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 0.5}};
  std::vector<std::array<int64_t, 3>> f = {{0, 1, 2}, {0, 2, 3}, {4, 5, 8}, {5, 6, 8}, {6, 7, 8}};
  MeshLoops loops = boundary_loops(v, f, 1e-6);
  REQUIRE(loops.loops.size() == 1);
  CHECK(std::fabs(signed_area(loops.loops[0])) == Approx(2.0));
  CHECK(merge_collinear(loops.loops[0]).size() == 4);
  // A decorative piece lying on top of the floor: the union outline is the big square.
  std::vector<Vec2> w = {{0, 0}, {3, 0}, {3, 2}, {0, 2}, {1, 0.5}, {2, 0.5}, {2, 1.5}, {1, 1.5}};
  std::vector<std::array<int64_t, 3>> g = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}};
  CHECK(boundary_loops(w, g, 1e-6).loops.size() == 2);
  Polygon u = union_outline(w, g, 0.01);
  REQUIRE(u.size() == 4);
  CHECK(signed_area(u) == Approx(6.0));
  for (const auto& c : u) CHECK((c[0] == 0 || c[0] == 3));  // snapped onto the exact mesh corners
}

TEST_CASE("minimum-area rectangle of a rotated box", "[data][geometry]") {
  double a = 0.3;
  std::vector<Vec2> pts;
  for (double sx : {-1.0, 1.0})
    for (double sy : {-1.0, 1.0})
      pts.push_back({5 + 0.45 * sx * std::cos(a) - 0.12 * sy * std::sin(a), 1 + 0.45 * sx * std::sin(a) + 0.12 * sy * std::cos(a)});
  OrientedRect r = min_area_rect(pts);
  CHECK(r.half_length == Approx(0.45));
  CHECK(r.half_depth == Approx(0.12));
  CHECK(r.centre[0] == Approx(5.0));
  CHECK(std::fabs(r.axis[0] * std::cos(a) + r.axis[1] * std::sin(a)) == Approx(1.0));
}

TEST_CASE("rasteriser camera and resize", "[data][raster]") {
  // A 1 x 1 m square at +X, +Y: right half, lower half of the image (+Y = 3D-FRONT +z is down).
  Polygon sq = {{1, 1}, {2, 1}, {2, 2}, {1, 2}};
  Mask m = rasterize_floor(sq, 64, 3.2);  // 0.1 m pixels, centres at -3.15 + 0.1 j
  auto at = [&](int i, int j) { return m.pixels[i * 64 + j]; };
  CHECK(at(42, 42) == 255);  // centre (1.05, 1.05)
  CHECK(at(42, 41) == 0);    // x = 0.95
  CHECK(at(51, 51) == 255);  // (1.95, 1.95)
  CHECK(at(52, 51) == 0);    // y = 2.05
  CHECK(at(21, 42) == 0);    // y = -1.05, the mirror image in Y: outside
  size_t on = 0;
  for (auto p : m.pixels) on += p != 0;
  CHECK(on == 100);
  Mask small = downsample_mask(rasterize_floor(ell(), 256, 3.1), 64);
  CHECK(small.size == 64);
  CHECK(mask_agreement(small, rasterize_floor(ell(), 64, 3.1)) > 0.99);
}

TEST_CASE("quarter-turn rotations are exact and turn fronts with the room", "[data][augment]") {
  Room r;
  r.room_type = "bedroom";
  r.floor_polygon = ell();
  Object o;
  o.label = "desk";
  o.obb = {1.0, 0.5, 0.4, 0.6, 0.3, 0.4, 0.25};
  r.objects.push_back(o);
  r.elements = walls_from_polygon(r.floor_polygon, 2.6);
  Room q = rotate_room(r, 1);
  // (1, 0.5) -> (-0.5, 1); the front v = (sin, cos) rotates by +90 degrees too.
  CHECK(q.objects[0].obb.cx == -0.5);
  CHECK(q.objects[0].obb.cy == 1.0);
  auto v0 = r.objects[0].obb.axis_y(), v1 = q.objects[0].obb.axis_y();
  CHECK(v1[0] == Approx(-v0[1]));
  CHECK(v1[1] == Approx(v0[0]));
  CHECK(signed_area(q.floor_polygon) == Approx(signed_area(r.floor_polygon)));
  for (size_t i = 0; i < q.elements.size(); ++i) {  // walls still point inward
    auto v = q.elements[i].obb.axis_y();
    CHECK(point_in_polygon(q.floor_polygon, q.elements[i].obb.cx + 0.05 * v[0], q.elements[i].obb.cy + 0.05 * v[1]));
  }
  Room back = rotate_room(rotate_room(rotate_room(q, 1), 1), 1);
  CHECK(back.objects[0].obb.cx == r.objects[0].obb.cx);
  CHECK(back.objects[0].obb.theta == Approx(r.objects[0].obb.theta));
  // The mask rotates with the polygon: the rasteriser's pixel grid is symmetric about the centre.
  Mask a = rasterize_floor(r.floor_polygon, 64, 3.1), b = rasterize_floor(q.floor_polygon, 64, 3.1);
  size_t same = 0;
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 64; ++j) same += a.pixels[i * 64 + j] == b.pixels[j * 64 + (63 - i)];
  CHECK(same >= 64 * 64 - 8);
}

TEST_CASE("element reduction merges the shortest walls explicitly", "[data][augment]") {
  Room r;
  r.floor_polygon = {{0, 0}, {4, 0}, {4, 1}, {4.1, 1.05}, {4, 1.1}, {4, 3}, {0, 3}};
  r.elements = walls_from_polygon(r.floor_polygon, 2.6);
  REQUIRE(r.elements.size() == 7);
  CHECK(reduce_elements(r, 5) == 2);
  CHECK(r.elements.size() == 5);
  CHECK(derive_m_max({r, r, r}, 99.5) == 5);
}

TEST_CASE("palette equals seaborn hls_palette(n, h=0.01, l=0.6, s=0.65)", "[data][render]") {
  // docs/design/metrics.md §1 table: bedroom n = 21, living/dining n = 24.
  const int bed[21][3] = {{219, 95, 87},  {219, 133, 87}, {219, 170, 87}, {219, 208, 87}, {192, 219, 87}, {155, 219, 87},
                          {117, 219, 87}, {87, 219, 95},  {87, 219, 133}, {87, 219, 170}, {87, 219, 208}, {87, 192, 219},
                          {87, 155, 219}, {87, 117, 219}, {95, 87, 219},  {133, 87, 219}, {170, 87, 219}, {208, 87, 219},
                          {219, 87, 192}, {219, 87, 155}, {219, 87, 117}};
  const int liv[24][3] = {{219, 95, 87},  {219, 128, 87}, {219, 161, 87}, {219, 194, 87}, {211, 219, 87}, {178, 219, 87},
                          {145, 219, 87}, {112, 219, 87}, {87, 219, 95},  {87, 219, 128}, {87, 219, 161}, {87, 219, 194},
                          {87, 211, 219}, {87, 178, 219}, {87, 145, 219}, {87, 112, 219}, {95, 87, 219},  {128, 87, 219},
                          {161, 87, 219}, {194, 87, 219}, {219, 87, 211}, {219, 87, 178}, {219, 87, 145}, {219, 87, 112}};
  for (int i = 0; i < 21; ++i) {
    auto c = palette_color(i, 21);
    CHECK((int(c[0]) == bed[i][0] && int(c[1]) == bed[i][1] && int(c[2]) == bed[i][2]));
  }
  for (int i = 0; i < 24; ++i) {
    auto c = palette_color(i, 24);
    CHECK((int(c[0]) == liv[i][0] && int(c[1]) == liv[i][1] && int(c[2]) == liv[i][2]));
  }
  CHECK(builtin_vocab("bedroom").num_classes() == 21);
  CHECK(builtin_vocab("livingroom").num_node_types() == 28);
  CHECK(builtin_vocab("bedroom").num_node_types() == 25);
}
