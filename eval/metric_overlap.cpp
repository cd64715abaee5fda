#include "eval/metric_overlap.h"

#include "eval/box_geometry.h"

namespace caslayout::eval {

SceneOverlap scene_overlap(const data::Room& room) {
  SceneOverlap s;
  const auto& ob = room.objects;
  for (size_t i = 0; i < ob.size(); ++i)
    for (size_t j = i + 1; j < ob.size(); ++j) {
      s.aabb += iou_aabb(ob[i].obb, ob[j].obb);
      s.obb += iou_obb(ob[i].obb, ob[j].obb);
      ++s.pairs;
    }
  if (s.pairs) s.aabb /= double(s.pairs), s.obb /= double(s.pairs);
  return s;
}

OverlapTally pairwise_overlap(const std::vector<data::Room>& rooms) {
  OverlapTally t;
  for (const auto& r : rooms) {
    SceneOverlap s = scene_overlap(r);
    if (!s.pairs) {
      ++t.rooms_without_pairs;
      continue;
    }
    t.aabb += s.aabb;
    t.obb += s.obb;
    ++t.rooms;
  }
  if (t.rooms) t.aabb /= double(t.rooms), t.obb /= double(t.rooms);
  return t;
}

}  // namespace caslayout::eval
