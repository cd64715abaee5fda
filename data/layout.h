#pragma once
// Plain room/layout types shared by every layer (data I/O, relations, metrics,
// training, sampling). No I/O here: readers live in data/*_io.*.
//
// Frame (docs/design/relations.md §1.2, docs/design/data.md §8): ground coordinates (X, Y) = 3D-FRONT
// (x, z), height Z = 3D-FRONT y, all in metres, relative to the room centre
// (floor-plan bounding-box centre). An OBB's yaw theta is ATISS's z_angle; its local
// axes in (X, Y) are u = (cos θ, −sin θ) (local +x, the object's own left) and
// v = (sin θ, cos θ) (local +y, its front).
#include <array>
#include <string>
#include <vector>

namespace caslayout::data {

struct Obb {
  double cx = 0, cy = 0, cz = 0;  // centre: ground X, ground Y, height Z
  double hx = 0, hy = 0, hz = 0;  // half-extents along local x (a), local y (b), up (h)
  double theta = 0;               // yaw, radians in [-pi, pi]

  // Local axes in the ground plane (see header comment).
  std::array<double, 2> axis_x() const;  // u, local +x ("left")
  std::array<double, 2> axis_y() const;  // v, local +y ("front")
  double z_bottom() const { return cz - hz; }
  double z_top() const { return cz + hz; }
};

// Building elements are zero-thickness OBBs (hy = 0) whose local +y points into the
// room; hx is half the segment length; [z_bottom, z_top] is the opening (doors,
// windows) or the wall's height.
enum class ElementKind { Wall, Door, Window };
const char* element_kind_name(ElementKind k);  // "wall", "door", "window"

struct Element {
  ElementKind kind = ElementKind::Wall;
  Obb obb;
};

struct Object {
  std::string label;  // class name in the room type's vocabulary, e.g. "double_bed"
  Obb obb;
  std::string jid;  // 3D-FUTURE model id, "" when unknown
};

struct Room {
  std::string uid;        // "<house>_<room instance id>" or the ATISS folder name
  std::string room_type;  // "bedroom", "livingroom", "diningroom"
  std::string split;      // "train", "val", "test" or "" when unknown
  std::vector<std::array<double, 2>> floor_polygon;  // ground (X, Y), counter-clockwise
  double ceiling = 2.8;                              // metres
  std::vector<Object> objects;
  std::vector<Element> elements;
  std::string scene_type;  // raw 3D-FRONT room type, lower case ("masterbedroom"), "" if unknown
};

}  // namespace caslayout::data
