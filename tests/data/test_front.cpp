// Raw 3D-FRONT houses (the two embedded ones): rooms, furniture boxes from the
// model tables, doors and windows snapped onto walls; one room checked against
// values worked out by hand from the house JSON and Models.csv.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>

#include "core/error.h"
#include "data/front_io.h"
#include "data/polygon.h"
#include "data/room_loader.h"
#include "tests/data/data_test_util.h"

using namespace caslayout;
using namespace caslayout::data;

namespace {
LoadOptions raw_options() {
  LoadOptions o;
  o.models_csv = test::samples("3dfront_raw/Models.csv");
  o.categories_csv = test::samples("3dfront_raw/ModelCategoryMapping.csv");
  return o;
}
const Room& find(const std::vector<Room>& rooms, const std::string& suffix) {
  for (const auto& r : rooms)
    if (r.uid.size() >= suffix.size() && r.uid.compare(r.uid.size() - suffix.size(), suffix.size(), suffix) == 0) return r;
  FAIL("no room " << suffix);
  return rooms[0];
}
}  // namespace

TEST_CASE("raw houses give bedrooms and living rooms with doors and windows on their walls", "[data][front]") {
  LoadReport rep;
  std::vector<Room> rooms = load_rooms(test::samples("3dfront_raw/houses"), raw_options(), &rep);
  CHECK(rep.format == "3dfront");
  CHECK(rep.skipped.empty());
  int bedrooms = 0, living = 0, doors = 0, windows = 0;
  for (const auto& r : rooms) {
    bedrooms += r.room_type == "bedroom";
    living += r.room_type == "livingroom";
    for (const auto& e : r.elements) {
      if (e.kind == ElementKind::Wall) continue;
      doors += e.kind == ElementKind::Door;
      windows += e.kind == ElementKind::Window;
      // On a wall: same line and orientation, within the wall's extent.
      bool on_wall = false;
      for (const auto& w : r.elements) {
        if (w.kind != ElementKind::Wall || std::fabs(std::remainder(w.obb.theta - e.obb.theta, 2 * M_PI)) > 1e-9) continue;
        auto u = w.obb.axis_x();
        double dx = e.obb.cx - w.obb.cx, dy = e.obb.cy - w.obb.cy;
        double along = dx * u[0] + dy * u[1], across = -dx * u[1] + dy * u[0];
        if (std::fabs(across) < 1e-9 && std::fabs(along) + e.obb.hx <= w.obb.hx + 1e-9) on_wall = true;
      }
      INFO(r.uid << " " << element_kind_name(e.kind) << " at " << e.obb.cx << ", " << e.obb.cy);
      CHECK(on_wall);
      CHECK(e.obb.hy == 0);
      CHECK(e.obb.z_bottom() >= -1e-9);
    }
  }
  CHECK(bedrooms == 3);
  CHECK(living == 2);
  CHECK(doors >= 4);
  CHECK(windows >= 2);
}

TEST_CASE("one raw room against hand-computed values", "[data][front]") {
  std::vector<Room> rooms = load_rooms(test::samples("3dfront_raw/houses/1d481334-3f7f-4a41-8d8c-8c6e05a9ac10.json"),
                                       raw_options());
  const Room& r = find(rooms, "_MasterBedroom-16040");
  // Floor mesh: x in [-6.2944, -2.1944], z in [-5.2395, -2.2595] -> centre (-4.2444, -3.7495), 4.10 x 2.98 m.
  REQUIRE(r.floor_polygon.size() == 4);
  auto b = bounds(r.floor_polygon);
  CHECK(b[0] == Approx(-2.05));
  CHECK(b[2] == Approx(2.05));
  CHECK(b[1] == Approx(-1.49));
  CHECK(b[3] == Approx(1.49));
  CHECK(r.ceiling == Approx(2.54));
  REQUIRE(r.objects.size() == 5);
  // King-size bed 7bf721bf: Models.csv min (-1.06538, -5.8e-5, -1.17722), max (1.06714, 1.02116, 1.17746) in
  // metres; pos (-4.52761627, 0, -4.04867940), identity rotation and scale. Centre = pos + (min+max)/2.
  const Object* bed = nullptr;
  for (const auto& o : r.objects)
    if (o.label == "double_bed") bed = &o;
  REQUIRE(bed);
  CHECK(bed->obb.cx == Approx(-4.52761627 + 0.00088 + 4.2444).margin(1e-9));
  CHECK(bed->obb.cy == Approx(-4.04867940 + 0.00012 + 3.7495).margin(1e-9));
  CHECK(bed->obb.cz == Approx(0.510551).margin(1e-9));
  CHECK(bed->obb.hx == Approx(1.06626));
  CHECK(bed->obb.hz == Approx(0.510609));
  CHECK(bed->obb.hy == Approx(1.17734));
  CHECK(bed->obb.theta == 0);
  // Wardrobe 02c42ff4: quaternion (0, -0.70711, 0, 0.70711) -> yaw -pi/2, front (sin, cos) = (-1, 0): it stands
  // against the +x wall (x = 2.05) and faces into the room; its back is 0.3629 m behind its centre.
  const Object* wardrobe = nullptr;
  for (const auto& o : r.objects)
    if (o.label == "wardrobe") wardrobe = &o;
  REQUIRE(wardrobe);
  CHECK(wardrobe->obb.theta == Approx(-M_PI / 2));
  CHECK(wardrobe->obb.cx == Approx(-2.5614572068956156 + 4.2444));
  CHECK(wardrobe->obb.cx + wardrobe->obb.hy == Approx(2.05).margin(0.01));
  // The door is a Door mesh of another room: x in [-2.1944, -1.9544] (inside the 0.24 m wall), z in
  // [-3.1895, -2.3095], y in [0, 2.0829]. Snapped onto the wall x = 2.05: centre z = 1.0, 0.88 m wide.
  int n_doors = 0;
  for (const auto& e : r.elements) {
    if (e.kind != ElementKind::Door) continue;
    ++n_doors;
    CHECK(e.obb.cx == Approx(2.05));
    CHECK(e.obb.cy == Approx(1.0));
    CHECK(e.obb.hx == Approx(0.44));
    CHECK(e.obb.z_bottom() == Approx(0.0).margin(1e-9));
    CHECK(e.obb.z_top() == Approx(2.0829));
    auto v = e.obb.axis_y();  // inward
    CHECK(v[0] == Approx(-1.0));
    CHECK(v[1] == Approx(0.0).margin(1e-12));
  }
  CHECK(n_doors == 1);
}

TEST_CASE("3D-FRONT conventions: yaw from quaternions and the Models.csv unit rule", "[data][front]") {
  bool tilted = false;
  CHECK(yaw_from_quaternion(0, 0, 0, 1, &tilted) == 0);
  CHECK(std::fabs(yaw_from_quaternion(0, 1, 0, 0, &tilted)) == Approx(M_PI));
  CHECK(yaw_from_quaternion(0, 0.70711, 0, 0.70711, &tilted) == Approx(M_PI / 2));
  CHECK_FALSE(tilted);
  double q = std::sqrt(0.5);
  yaw_from_quaternion(q, 0, 0, q, &tilted);  // 90 degrees about x
  CHECK(tilted);
  ModelInfo cm;
  cm.min = {-13.283, 0, -13.283}, cm.max = {13.283, 190.1, 13.283};
  CHECK(model_unit_scale(cm, 1.9) == 0.01);
  CHECK(model_unit_scale(cm, 0) == 0.01);
  ModelInfo m;
  m.min = {-0.38, 0, -0.41}, m.max = {0.38, 0.99, 0.41};
  CHECK(model_unit_scale(m, 0.99) == 1.0);
  ModelInfo wide;  // 15 m: ambiguous by size alone, decided by the entry's own size field
  wide.min = {0, 0, 0}, wide.max = {15, 1, 1};
  CHECK(model_unit_scale(wide, 0.15) == 0.01);
  CHECK(model_unit_scale(wide, 15) == 1.0);
}

TEST_CASE("raw houses without model tables are a clear error", "[data][front]") {
  try {
    load_rooms(test::samples("3dfront_raw/houses"));
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    CHECK_THAT(e.what(), Catch::Contains("--models-csv"));
  }
}
