#pragma once
// Rooms and scratch folders for the output tests: an L-shaped bedroom made by
// hand (walls from its floor, a door, a window, objects at several yaws) and
// real rooms from the embedded ATISS samples.
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "data/atiss_io.h"
#include "data/file_util.h"
#include "data/layout.h"
#include "data/polygon.h"

namespace caslayout::infer::test {

inline std::string source_dir() { return CASLAYOUT_SOURCE_DIR; }

// A fresh empty directory under the build tree.
inline std::string scratch_dir(const std::string& name) {
  std::filesystem::path p = std::filesystem::path(CASLAYOUT_BINARY_DIR) / "test_scratch" / "infer" / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

inline data::Object make_object(const std::string& label, double cx, double cy, double cz, double hx, double hy,
                                double hz, double theta) {
  data::Object o;
  o.label = label;
  o.obb = {cx, cy, cz, hx, hy, hz, theta};
  return o;
}

// L-shaped bedroom (counter-clockwise, centred on its bounding box) with a door
// and a window on the walls, a bed, two nightstands and a rotated wardrobe.
inline data::Room l_bedroom(const std::string& uid = "test_L#0") {
  data::Room r;
  r.uid = uid;
  r.room_type = "bedroom";
  r.ceiling = 2.7;
  r.floor_polygon = {{-2.0, -1.5}, {2.0, -1.5}, {2.0, 0.3}, {0.5, 0.3}, {0.5, 1.5}, {-2.0, 1.5}};
  r.elements = data::walls_from_polygon(r.floor_polygon, r.ceiling);
  data::Element door = r.elements[0];  // on the wall y = -1.5, inward +y
  door.kind = data::ElementKind::Door;
  door.obb.hx = 0.45;
  door.obb.cz = 1.0, door.obb.hz = 1.0;
  data::Element win = r.elements[5];
  win.kind = data::ElementKind::Window;
  win.obb.hx = 0.6;
  win.obb.cz = 1.5, win.obb.hz = 0.6;
  r.elements.push_back(door);
  r.elements.push_back(win);
  r.objects.push_back(make_object("double_bed", -0.9, 0.4, 0.45, 0.95, 1.05, 0.45, 0.0));
  r.objects.push_back(make_object("nightstand", -1.9 + 0.2, -0.9, 0.25, 0.22, 0.2, 0.25, M_PI / 2));
  r.objects.push_back(make_object("nightstand", 0.2, 1.25, 0.25, 0.22, 0.2, 0.25, -M_PI));
  r.objects.push_back(make_object("wardrobe", 1.6, -0.6, 1.1, 0.5, 0.3, 1.1, -0.7));
  return r;
}

// The first `n` rooms of an embedded ATISS sample tree.
inline std::vector<data::Room> sample_rooms(const std::string& type, size_t n) {
  std::string dir = source_dir() + "/samples/ssr3dfront/" + type;
  data::AtissTreeFiles t = data::scan_atiss_tree(dir);
  std::vector<data::Room> out;
  for (size_t i = 0; i < t.room_dirs.size() && out.size() < n; ++i) {
    data::AtissRoomOptions ao;
    ao.room_type = type;
    out.push_back(data::read_atiss_room(t.room_dirs[i], ao).room);
  }
  return out;
}

}  // namespace caslayout::infer::test
