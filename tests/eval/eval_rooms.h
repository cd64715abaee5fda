#pragma once
// Hand-built rooms for the metric tests: rectangles and boxes whose metric
// values can be worked out on paper.
#include <string>
#include <vector>

#include "data/layout.h"

namespace caslayout::eval::testing {

inline data::Obb box(double cx, double cy, double hx, double hy, double hz = 0.5, double theta = 0, double z_bottom = 0) {
  data::Obb b;
  b.cx = cx, b.cy = cy, b.cz = z_bottom + hz;
  b.hx = hx, b.hy = hy, b.hz = hz;
  b.theta = theta;
  return b;
}

// A counter-clockwise rectangle [x0, x1] x [y0, y1].
inline std::vector<std::array<double, 2>> rect(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

inline data::Room room(const std::string& uid, std::vector<std::array<double, 2>> floor,
                       std::vector<data::Object> objects = {}, const std::string& type = "bedroom") {
  data::Room r;
  r.uid = uid;
  r.room_type = type;
  r.floor_polygon = std::move(floor);
  r.objects = std::move(objects);
  return r;
}

inline data::Object obj(const std::string& label, const data::Obb& b) {
  data::Object o;
  o.label = label;
  o.obb = b;
  return o;
}

}  // namespace caslayout::eval::testing
