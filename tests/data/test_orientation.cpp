// docs/design/relations.md §1.4: the front-axis convention checked on data. Dining chairs
// within 1.5 m of a dining table must face it (v_chair · (c_table - c_chair) > 0)
// in more than 90% of pairs.
#include <catch2/catch.hpp>

#include <cmath>

#include "data/room_loader.h"
#include "tests/data/data_test_util.h"

using namespace caslayout::data;

namespace {
std::pair<int, int> chairs_facing_tables(const std::vector<Room>& rooms) {
  int pairs = 0, facing = 0;
  for (const auto& r : rooms)
    for (const auto& c : r.objects) {
      if (c.label != "dining_chair") continue;
      for (const auto& t : r.objects) {
        if (t.label != "dining_table") continue;
        double dx = t.obb.cx - c.obb.cx, dy = t.obb.cy - c.obb.cy;
        if (std::hypot(dx, dy) > 1.5) continue;
        auto v = c.obb.axis_y();
        ++pairs;
        facing += v[0] * dx + v[1] * dy > 0;
      }
    }
  return {facing, pairs};
}
}  // namespace

TEST_CASE("dining chairs face their tables (samples)", "[data][orientation]") {
  std::vector<Room> rooms = load_rooms(test::samples("ssr3dfront/diningroom"));
  auto more = load_rooms(test::samples("ssr3dfront/livingroom"));
  rooms.insert(rooms.end(), more.begin(), more.end());
  auto [facing, pairs] = chairs_facing_tables(rooms);
  INFO(facing << " of " << pairs << " chair-table pairs");
  REQUIRE(pairs >= 50);
  CHECK(facing >= 0.9 * pairs);
}
