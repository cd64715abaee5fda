#pragma once
// Pairwise box overlap inside a scene (docs/design/metrics.md §5, DiffuScene's reading): the
// IoU of every pair i < j of the scene's objects, zeros included, averaged per
// scene, then over scenes. Both variants: AABB of the OBB corners (paper
// comparable) and the exact upright-OBB IoU. Scenes with fewer than two objects
// have no pair and are left out of the mean (counted in `rooms_without_pairs`).
#include <vector>

#include "data/layout.h"

namespace caslayout::eval {

struct SceneOverlap {
  double aabb = 0, obb = 0;  // means over pairs
  long pairs = 0;
};
SceneOverlap scene_overlap(const data::Room& room);

struct OverlapTally {
  double aabb = 0, obb = 0;  // means over scenes with a pair
  long rooms = 0, rooms_without_pairs = 0;
};
OverlapTally pairwise_overlap(const std::vector<data::Room>& rooms);

}  // namespace caslayout::eval
