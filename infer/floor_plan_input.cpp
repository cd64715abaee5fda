#include "infer/floor_plan_input.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "core/error.h"
#include "data/file_util.h"
#include "data/json_cursor.h"
#include "data/polygon.h"
#include "data/room_loader.h"
#include "data/vocab.h"

namespace caslayout::infer {

namespace {

// Distance from p to segment ab.
double segment_distance(const data::Vec2& p, const data::Vec2& a, const data::Vec2& b) {
  const double dx = b[0] - a[0], dy = b[1] - a[1];
  const double l2 = dx * dx + dy * dy;
  double t = l2 > 0 ? ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2 : 0.0;
  t = std::max(0.0, std::min(1.0, t));
  const double ex = a[0] + t * dx - p[0], ey = a[1] + t * dy - p[1];
  return std::sqrt(ex * ex + ey * ey);
}

double boundary_distance(const data::Polygon& poly, const data::Vec2& p) {
  double d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < poly.size(); ++i) d = std::min(d, segment_distance(p, poly[i], poly[(i + 1) % poly.size()]));
  return d;
}

data::Vec2 point(const data::JsonCursor& c) {
  std::vector<double> v = c.as_doubles(2);
  return {v[0], v[1]};
}

data::Element opening(const data::JsonCursor& c, data::ElementKind kind, const data::Polygon& poly, double dflt_bottom,
                      double dflt_top) {
  c.reject_unknown_keys({"from", "to", "bottom", "top"});
  const data::Vec2 a = point(c.at("from")), b = point(c.at("to"));
  const double bottom = c.get_double("bottom", dflt_bottom), top = c.get_double("top", dflt_top);
  if (!(top > bottom)) c.fail("expected bottom < top (metres above the floor)");
  const double dx = b[0] - a[0], dy = b[1] - a[1], len = std::sqrt(dx * dx + dy * dy);
  if (!(len > 1e-3)) c.at("to").fail("an opening needs two distinct end points");
  constexpr double kTol = 0.25;  // metres: how far an opening may lie from the walls
  for (const auto* e : {&a, &b})
    if (boundary_distance(poly, *e) > kTol)
      c.fail("the opening is not on the floor plan's boundary (an end point is more than 0.25 m from every wall)");
  data::Element el;
  el.kind = kind;
  data::Obb& o = el.obb;
  o.cx = 0.5 * (a[0] + b[0]);
  o.cy = 0.5 * (a[1] + b[1]);
  o.cz = 0.5 * (bottom + top);
  o.hx = 0.5 * len;
  o.hy = 0;
  o.hz = 0.5 * (top - bottom);
  // Local +y = (sin θ, cos θ) must point into the room: take the side of the
  // segment whose nearby point lies inside the polygon.
  double nx = -dy / len, ny = dx / len;
  if (!data::point_in_polygon(poly, o.cx + 0.05 * nx, o.cy + 0.05 * ny)) nx = -nx, ny = -ny;
  o.theta = std::atan2(nx, ny);
  return el;
}

}  // namespace

bool is_floor_plan_file(const std::string& path) {
  if (data::is_directory(path) || !data::path_exists(path)) return false;
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext != ".json") return false;
  try {
    data::JsonCursor root = data::JsonCursor::parse_file(path);
    if (!root.is_object()) return false;
    if (root.has("format")) return root.at("format").is_string() && root.at("format").as_string() == "caslayout-floor-plan";
    return root.has("polygon");
  } catch (const InputError&) {
    return false;  // not JSON: the room loader reports it
  }
}

data::Room read_floor_plan(const std::string& path, const std::string& room_type_default) {
  data::JsonCursor root = data::JsonCursor::parse_file(path);
  if (!root.is_object()) root.fail("expected a floor-plan object {\"polygon\": [[x, y], ...], ...}");
  root.reject_unknown_keys({"format", "version", "uid", "room_type", "ceiling", "polygon", "doors", "windows", "comment"});
  if (root.has("format") && root.at("format").as_string() != "caslayout-floor-plan")
    root.at("format").fail("expected \"caslayout-floor-plan\"");
  if (root.has("version") && root.at("version").as_int() != 1) root.at("version").fail("this build reads version 1");
  data::Room r;
  r.uid = root.get_string("uid", std::filesystem::path(path).stem().string());
  r.room_type = root.has("room_type") ? data::canonical_room_type(root.at("room_type").as_string()) : room_type_default;
  r.ceiling = root.get_double("ceiling", 2.8);
  if (!(r.ceiling > 0.5 && r.ceiling < 20)) root.at("ceiling").fail("expected a ceiling height in metres (0.5 .. 20)");
  if (!root.has("polygon")) root.fail("missing \"polygon\": the floor outline as [[x, y], ...] in metres");
  data::JsonCursor pc = root.at("polygon");
  if (!pc.is_array()) pc.fail("expected an array of [x, y] points");
  if (pc.size() < 3)
    pc.fail("a floor polygon needs at least 3 points, found " + std::to_string(pc.size()));
  for (size_t i = 0; i < pc.size(); ++i) r.floor_polygon.push_back(point(pc.at(i)));
  if (data::signed_area(r.floor_polygon) < 0) std::reverse(r.floor_polygon.begin(), r.floor_polygon.end());
  const std::string problem = data::polygon_problem(r.floor_polygon);
  if (!problem.empty()) pc.fail("bad floor polygon: " + problem);
  r.elements = data::walls_from_polygon(data::merge_collinear(r.floor_polygon), r.ceiling);
  for (const char* key : {"doors", "windows"}) {
    if (!root.has(key)) continue;
    data::JsonCursor arr = root.at(key);
    if (!arr.is_array()) arr.fail("expected an array of {\"from\": [x, y], \"to\": [x, y], \"bottom\", \"top\"}");
    const bool door = std::string(key) == "doors";
    for (size_t i = 0; i < arr.size(); ++i)
      r.elements.push_back(opening(arr.at(i), door ? data::ElementKind::Door : data::ElementKind::Window, r.floor_polygon,
                                   door ? 0.0 : 0.9, door ? 2.1 : 2.1));
  }
  return r;
}

std::vector<data::Room> read_room_input(const std::string& path, const RoomInputOptions& opt) {
  std::vector<data::Room> rooms;
  if (is_floor_plan_file(path)) {
    rooms.push_back(read_floor_plan(path, opt.room_type));
  } else {
    if (!data::path_exists(path))
      throw InputError(SourceLoc{path, 0, 0, ""}, "no such file or folder (expected a floor plan, a room JSON or an ATISS room folder or tree)");
    data::LoadOptions lo;
    lo.room_type = opt.room_type;
    lo.split = opt.split;
    data::LoadReport rep;
    rooms = data::load_rooms(path, lo, &rep);
    if (rooms.empty())
      throw InputError(SourceLoc{path, 0, 0, ""},
                       "no " + opt.room_type + " rooms found" + (opt.split.empty() ? "" : " in split \"" + opt.split + "\"") +
                           " (" + std::to_string(rep.skipped.size()) + " skipped)");
  }
  for (const auto& r : rooms)
    if (!r.room_type.empty() && r.room_type != opt.room_type)
      throw InputError(SourceLoc{path, 0, 0, "room " + r.uid},
                       "a " + r.room_type + " cannot be sampled with " + opt.room_type + " models");
  if (opt.limit > 0 && static_cast<int>(rooms.size()) > opt.limit) rooms.resize(static_cast<size_t>(opt.limit));
  return rooms;
}

std::vector<data::Room> read_task_rooms(const std::string& path, const RoomInputOptions& opt) {
  if (!path.empty()) return read_room_input(path, opt);
  data::Room r;
  r.uid = "no_floor_plan";
  r.room_type = opt.room_type;
  return {r};
}

}  // namespace caslayout::infer
