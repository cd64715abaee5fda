#include "infer/mesh_export.h"

#include <cmath>
#include <map>

#include "core/error.h"
#include "data/polygon.h"
#include "data/render.h"
#include "data/triangulate.h"

namespace caslayout::infer {

namespace {

using P3 = std::array<double, 3>;  // export frame (X, height, Y)

constexpr std::array<uint8_t, 3> kFloorColor = {220, 220, 220};
constexpr std::array<uint8_t, 3> kUnknownColor = {255, 0, 255};

P3 sub(const P3& a, const P3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
P3 cross3(const P3& a, const P3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot3(const P3& a, const P3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Appends triangle (a, b, c) of `part`, flipped if needed so that its normal
// points along `outward` (so the winding never depends on the yaw's sign).
void add_triangle(MeshPart* part, uint32_t a, uint32_t b, uint32_t c, const P3& outward) {
  auto p = [&](uint32_t i) { return P3{part->positions[i][0], part->positions[i][1], part->positions[i][2]}; };
  P3 n = cross3(sub(p(b), p(a)), sub(p(c), p(a)));
  if (dot3(n, outward) < 0) std::swap(b, c);
  part->triangles.push_back({a, b, c});
}

// A box with ground centre (cx, cy), local ground axes u, v, half extents
// (hx, hy) on them and height range [z0, z1]: 8 corners, 12 outward triangles.
void add_box(MeshPart* part, double cx, double cy, std::array<double, 2> u, std::array<double, 2> v, double hx,
             double hy, double z0, double z1) {
  const uint32_t base = static_cast<uint32_t>(part->positions.size());
  const double zc = 0.5 * (z0 + z1), hz = 0.5 * (z1 - z0);
  // Corner k: bit 0 = sign along u, bit 1 = along v, bit 2 = up.
  for (int k = 0; k < 8; ++k) {
    double su = (k & 1) ? 1 : -1, sv = (k & 2) ? 1 : -1, sz = (k & 4) ? 1 : -1;
    double gx = cx + su * hx * u[0] + sv * hy * v[0];
    double gy = cy + su * hx * u[1] + sv * hy * v[1];
    part->positions.push_back({static_cast<float>(gx), static_cast<float>(zc + sz * hz), static_cast<float>(gy)});
  }
  const P3 axis[3] = {{u[0], 0, u[1]}, {v[0], 0, v[1]}, {0, 1, 0}};
  for (int a = 0; a < 3; ++a) {
    const int b1 = 1 << ((a + 1) % 3), b2 = 1 << ((a + 2) % 3);
    for (int s = 0; s < 2; ++s) {
      const uint32_t bit = s ? (1u << a) : 0u;
      // The face's four corners in cyclic order around it.
      uint32_t q[4] = {bit, bit | b1, bit | b1 | b2, bit | b2};
      P3 out = axis[a];
      if (!s) out = {-out[0], -out[1], -out[2]};
      add_triangle(part, base + q[0], base + q[1], base + q[2], out);
      add_triangle(part, base + q[0], base + q[2], base + q[3], out);
    }
  }
}

std::string two_digits(size_t i) { return i < 10 ? "0" + std::to_string(i) : std::to_string(i); }

}  // namespace

SceneMesh room_box_mesh(const data::Room& room, const data::Vocab& vocab, const MeshOptions& opt) {
  SceneMesh m;
  m.name = room.uid;
  std::map<std::string, int> mat_index;
  auto material = [&](const std::string& name, std::array<uint8_t, 3> rgb) {
    auto it = mat_index.find(name);
    if (it != mat_index.end()) return it->second;
    int i = static_cast<int>(m.materials.size());
    m.materials.push_back({name, rgb});
    mat_index[name] = i;
    return i;
  };

  if (opt.floor && room.floor_polygon.size() >= 3) {
    MeshPart f;
    f.name = "floor";
    f.material = material("floor", kFloorColor);
    for (const auto& q : room.floor_polygon)
      f.positions.push_back({static_cast<float>(q[0]), 0.0f, static_cast<float>(q[1])});
    for (const auto& t : data::triangulate_polygon(room.floor_polygon))
      add_triangle(&f, static_cast<uint32_t>(t[0]), static_cast<uint32_t>(t[1]), static_cast<uint32_t>(t[2]),
                   P3{0, 1, 0});
    if (!f.triangles.empty()) m.parts.push_back(std::move(f));
  }

  for (size_t i = 0; i < room.objects.size(); ++i) {
    const auto& o = room.objects[i];
    MeshPart p;
    p.name = "obj" + two_digits(i) + "_" + o.label;
    p.label = o.label;
    p.jid = o.jid;
    int ci = vocab.class_index(o.label);
    p.material = ci >= 0 ? material("cls_" + o.label, data::palette_color(ci, vocab.num_classes()))
                         : material("cls_unknown", kUnknownColor);
    add_box(&p, o.obb.cx, o.obb.cy, o.obb.axis_x(), o.obb.axis_y(), o.obb.hx, o.obb.hy, o.obb.z_bottom(),
            o.obb.z_top());
    m.parts.push_back(std::move(p));
  }

  if (opt.walls) {
    std::vector<data::Element> els = room.elements;
    bool has_walls = false;
    for (const auto& e : els) has_walls = has_walls || e.kind == data::ElementKind::Wall;
    if (!has_walls && room.floor_polygon.size() >= 3) {
      auto walls = data::walls_from_polygon(room.floor_polygon, room.ceiling);
      els.insert(els.begin(), walls.begin(), walls.end());
    }
    size_t counts[3] = {0, 0, 0};
    for (const auto& e : els) {
      const int k = static_cast<int>(e.kind);
      MeshPart p;
      p.name = std::string(data::element_kind_name(e.kind)) + two_digits(counts[k]++);
      const bool wall = e.kind == data::ElementKind::Wall;
      p.material = wall ? material("wall", data::kWallColor)
                   : e.kind == data::ElementKind::Door ? material("door", data::kDoorColor)
                                                       : material("window", data::kWindowColor);
      auto u = e.obb.axis_x(), v = e.obb.axis_y();  // v points into the room
      const double t = opt.wall_thickness;
      const double hy = wall ? 0.5 * t : 0.5 * t + opt.opening_overhang;
      // Centre half a thickness outside the wall line, so the inner face is the room edge.
      add_box(&p, e.obb.cx - 0.5 * t * v[0], e.obb.cy - 0.5 * t * v[1], u, v, e.obb.hx, hy, e.obb.z_bottom(),
              e.obb.z_top());
      m.parts.push_back(std::move(p));
    }
  }
  return m;
}

}  // namespace caslayout::infer
