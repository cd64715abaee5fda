#include "data/layout.h"

#include <cmath>

namespace caslayout::data {

std::array<double, 2> Obb::axis_x() const { return {std::cos(theta), -std::sin(theta)}; }
std::array<double, 2> Obb::axis_y() const { return {std::sin(theta), std::cos(theta)}; }

const char* element_kind_name(ElementKind k) {
  switch (k) {
    case ElementKind::Wall: return "wall";
    case ElementKind::Door: return "door";
    case ElementKind::Window: return "window";
  }
  return "?";
}

}  // namespace caslayout::data
