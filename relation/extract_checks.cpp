#include "relation/extract_checks.h"

#include "relation/extract_geometry.h"

namespace caslayout::relation {

void FrameChecks::add(const FrameChecks& o) {
  chair_table_pairs += o.chair_table_pairs;
  chairs_facing_table += o.chairs_facing_table;
  nightstands_left += o.nightstands_left;
  nightstands_right += o.nightstands_right;
}

namespace {
bool is_bed(const std::string& label) {
  return label == "double_bed" || label == "single_bed" || label == "kids_bed";
}
}  // namespace

FrameChecks frame_checks(const data::Room& room) {
  FrameChecks fc;
  std::vector<Box> boxes;
  for (const auto& o : room.objects) boxes.push_back(Box::from_obb(o.obb));
  for (size_t i = 0; i < room.objects.size(); ++i) {
    const auto& oi = room.objects[i];
    for (size_t j = 0; j < room.objects.size(); ++j) {
      if (i == j) continue;
      const auto& oj = room.objects[j];
      if (oi.label == "dining_chair" && oj.label == "dining_table" &&
          box_distance(boxes[i], boxes[j]) < 1.5) {
        ++fc.chair_table_pairs;
        // The table's centre in the chair's frame: in front means local y > 0.
        if (boxes[i].to_local(boxes[j].cx, boxes[j].cy)[1] > 0) ++fc.chairs_facing_table;
      }
      if (oi.label == "nightstand" && is_bed(oj.label) && box_distance(boxes[i], boxes[j]) < 1.0) {
        const double x = boxes[j].to_local(boxes[i].cx, boxes[i].cy)[0];
        if (x > 0)
          ++fc.nightstands_left;
        else
          ++fc.nightstands_right;
      }
    }
  }
  return fc;
}

}  // namespace caslayout::relation
