#pragma once
// Hand-built rooms for the relation tests. Frame reminder (data/layout.h): with yaw
// theta, an object's front is (sin t, cos t) and its left is (cos t, -sin t); so at
// theta = 0 it faces +Y and +X is its left, and theta = pi faces -Y.
#include <cmath>
#include <string>
#include <vector>

#include "core/math_constants.h"
#include "data/layout.h"
#include "relation/extract.h"
#include "relation/relation_config.h"

namespace caslayout::relation::test {

inline data::Object obj(const std::string& label, double cx, double cy, double hx, double hy,
                        double theta = 0, double z_bot = 0, double hz = 0.4,
                        const std::string& jid = "") {
  data::Object o;
  o.label = label;
  o.obb.cx = cx;
  o.obb.cy = cy;
  o.obb.hx = hx;
  o.obb.hy = hy;
  o.obb.hz = hz;
  o.obb.cz = z_bot + hz;
  o.obb.theta = theta;
  o.jid = jid.empty() ? label + "-model" : jid;
  return o;
}

// A wall, door or window segment centred at (cx, cy), `half` long, +y (inward) at yaw theta.
inline data::Element element(data::ElementKind kind, double cx, double cy, double half,
                             double theta, double z0 = 0, double z1 = 2.1) {
  data::Element e;
  e.kind = kind;
  e.obb.cx = cx;
  e.obb.cy = cy;
  e.obb.hx = half;
  e.obb.hy = 0;
  e.obb.cz = 0.5 * (z0 + z1);
  e.obb.hz = 0.5 * (z1 - z0);
  e.obb.theta = theta;
  return e;
}

// Counter-clockwise rectangle [-w, w] x [-h, h].
inline std::vector<std::array<double, 2>> rect_polygon(double w, double h) {
  return {{-w, -h}, {w, -h}, {w, h}, {-w, h}};
}

inline data::Room room(const std::string& type, std::vector<data::Object> objects, double w = 4,
                       double h = 4) {
  data::Room r;
  r.uid = "test_" + type;
  r.room_type = type;
  r.split = "train";
  r.floor_polygon = rect_polygon(w, h);
  r.objects = std::move(objects);
  return r;
}

inline RelationConfig config(const std::string& type) {
  return load_relation_config(std::string(CASLAYOUT_SOURCE_DIR) + "/configs/relations/" + type +
                              ".json");
}

// Turns the whole room by `angle` about the origin, then shifts it by (tx, ty).
inline data::Room rigid_motion(const data::Room& in, double angle, double tx, double ty) {
  data::Room r = in;
  const double c = std::cos(angle), s = std::sin(angle);
  auto move = [&](double& x, double& y) {
    const double nx = c * x - s * y + tx, ny = s * x + c * y + ty;
    x = nx;
    y = ny;
  };
  // A CCW turn by `angle` in (X, Y) sends u = (cos t, -sin t) to (cos(t - angle), -sin(t - angle)):
  // the yaw decreases by `angle`.
  auto turn = [&](double& theta) {
    theta -= angle;
    while (theta > kPi) theta -= 2 * kPi;
    while (theta < -kPi) theta += 2 * kPi;
  };
  for (auto& o : r.objects) move(o.obb.cx, o.obb.cy), turn(o.obb.theta);
  for (auto& e : r.elements) move(e.obb.cx, e.obb.cy), turn(e.obb.theta);
  for (auto& p : r.floor_polygon) move(p[0], p[1]);
  return r;
}

}  // namespace caslayout::relation::test
