#include "data/atiss_filter.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "data/polygon.h"

namespace caslayout::data {

namespace {
// 1e-05 -> "1e-5", 4 -> "4" (the manifest's spelling of the rule names).
std::string fmt_num(double v) {
  std::ostringstream os;
  os << v;
  std::string s = os.str();
  size_t e = s.find("e-0");
  if (e != std::string::npos) s.erase(e + 2, 1);
  return s;
}
std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
}  // namespace

std::vector<std::string> atiss_filter_reasons(const Room& room, const RoomFacts& facts, const DataConfig& cfg) {
  const AtissFilterConfig& f = cfg.filter;
  std::vector<std::string> why;
  std::string type = lower(room.scene_type.empty() ? room.room_type : room.scene_type);
  if (!f.room_type_contains.empty() && type.find(f.room_type_contains) == std::string::npos)
    why.push_back("room_type_mismatch");
  // ATISS counts every parsed furniture item, including the ones it cannot map.
  int n = facts.n_source_objects >= 0 ? facts.n_source_objects : static_cast<int>(room.objects.size());
  if (n < f.min_boxes) why.push_back("fewer_than_" + std::to_string(f.min_boxes) + "_boxes");
  if (n > f.max_boxes) why.push_back("more_than_" + std::to_string(f.max_boxes) + "_boxes");
  if (facts.n_unmapped > 0) why.push_back("unmapped_object");
  if (!facts.room_id.empty() && f.invalid_rooms.count(facts.room_id)) why.push_back("invalid_room");
  const std::vector<std::string>* jids = &facts.source_jids;
  std::vector<std::string> room_jids;
  if (jids->empty()) {
    for (const auto& o : room.objects) room_jids.push_back(o.jid);
    jids = &room_jids;
  }
  for (const auto& j : *jids)
    if (f.black_list.count(j)) {
      why.push_back("black_listed_jid");
      break;
    }
  if (!f.require_any_of.empty()) {
    bool found = std::any_of(room.objects.begin(), room.objects.end(), [&](const Object& o) {
      return std::find(f.require_any_of.begin(), f.require_any_of.end(), o.label) != f.require_any_of.end();
    });
    if (!found) why.push_back("no_bed");
  }
  // Union of the boxes in height: top <= max_box_top, bottom >= min_box_bottom.
  bool below = false, above = false;
  for (const auto& o : room.objects) {
    below |= o.obb.z_bottom() < f.min_box_bottom;
    above |= o.obb.z_top() > f.max_box_top;
  }
  if (below) why.push_back("box_below_floor");
  if (above) why.push_back("box_top_above_" + fmt_num(f.max_box_top) + "m");
  if (!room.floor_polygon.empty()) {
    auto b = bounds(room.floor_polygon);
    if (b[2] - b[0] > f.max_floor_extent + 1e-9 || b[3] - b[1] > f.max_floor_extent + 1e-9)
      why.push_back("floor_larger_than_limit");
  }
  bool scale_bad = facts.scale_known ? (facts.min_scale < f.min_scale || facts.max_scale > f.max_scale)
                                     : (facts.scale_flag_known && facts.scale_out_of_range);
  if (scale_bad) why.push_back("instance_scale_outside_" + fmt_num(f.min_scale) + ".." + fmt_num(f.max_scale));
  return why;
}

}  // namespace caslayout::data
