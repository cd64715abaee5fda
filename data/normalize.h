#pragma once
// Min-max scaling of node attributes to [-1, 1] (docs/design/data.md §8, docs/design/cascade.md §4),
// fitted on the training (+ validation) rooms. Ground X/Y bounds are symmetric
// and isotropic, B = max |X|, |Y| over both axes, so the 90-degree rotation
// augmentation never leaves [-1, 1]; height Z and the half sizes use the data
// range per axis. Furniture and building elements have separate bounds (walls
// are metres long and zero-thick, furniture is not). Angles are encoded as
// (cos, sin), unscaled. Store a Normalizer in the checkpoint header and never
// refit it at inference.
#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "data/layout.h"

namespace caslayout::data {

class JsonCursor;

struct Bounds {
  double ground = 1;                        // |X|, |Y| <= ground
  double z_lo = 0, z_hi = 1;                // centre height
  std::array<double, 3> size_lo{}, size_hi{1, 1, 1};  // half sizes (hx, hy, hz)

  // Scaled values, clipped to [-1, 1]. Layout: t = (X, Y, Z), s = (hx, hy, hz).
  std::array<float, 3> scale_translation(const Obb& b) const;
  std::array<float, 3> scale_size(const Obb& b) const;
  // Inverse maps (no clipping).
  void unscale(const std::array<float, 3>& t, const std::array<float, 3>& s, Obb* b) const;
};

struct Normalizer {
  Bounds furniture, elements;
  std::string fitted_on;  // description, e.g. "bedroom train+val, 806 rooms"
};

// Fits both bounds on rooms (which the caller restricts to train(+val)).
// Degenerate ranges (all equal) are widened so scaling stays finite.
Normalizer fit_normalizer(const std::vector<Room>& rooms, const std::string& description = "");

nlohmann::json normalizer_to_json(const Normalizer& n);
Normalizer normalizer_from_json(const JsonCursor& c);

}  // namespace caslayout::data
