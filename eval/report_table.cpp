#include "eval/report_table.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

namespace caslayout::eval {

std::string paper_value(const std::string& key, const std::string& room_type) {
  // CasLayout rows of the paper (docs/design/metrics.md §12, docs/design/relations.md §8). "w / w/o" =
  // with / without floor plan. R_out and R_walk come from the paper's physical-
  // plausibility table (CasLayout-G; the table does not name a room type).
  static const std::map<std::string, std::map<std::string, std::string>> v = {
      {"tkl", {{"bedroom", "0.95 / 0.26"}, {"livingroom", "1.15 / 0.24"}, {"diningroom", "1.61 / 0.60"}}},
      {"iou_aabb", {{"bedroom", "0.55 / 0.35"}, {"livingroom", "0.40 / 0.37"}, {"diningroom", "0.43 / 0.45"}}},
      {"r_out", {{"*", "18.21 (-G)"}}},
      {"r_walk", {{"*", "88.72 (-G)"}}},
      {"openings", {{"bedroom", "9.05"}, {"livingroom", "6.97"}, {"diningroom", "8.75"}}},
      {"compliance_direction", {{"bedroom", "89.57 / 92.49"}, {"livingroom", "85.98 / 88.62"}, {"diningroom", "86.53 / 88.03"}}},
      {"compliance_distance", {{"bedroom", "91.81 / 93.48"}, {"livingroom", "88.87 / 90.07"}, {"diningroom", "89.66 / 90.82"}}},
      {"compliance_alignment", {{"bedroom", "93.02 / 94.35"}, {"livingroom", "90.11 / 90.84"}, {"diningroom", "91.03 / 92.19"}}},
      {"compliance_symmetry", {{"bedroom", "94.92 / 95.08"}, {"livingroom", "92.93 / 93.04"}, {"diningroom", "92.56 / 92.96"}}},
      {"compliance_wall_distance", {{"bedroom", "89.89"}, {"livingroom", "88.42"}, {"diningroom", "88.91"}}},
      {"compliance_door_window_distance", {{"bedroom", "94.80"}, {"livingroom", "91.67"}, {"diningroom", "92.08"}}},
      {"diversity_nearest", {{"*", "3.17"}}},
      {"diversity_group", {{"*", "25.52"}}},
  };
  auto it = v.find(key);
  if (it == v.end()) return "";
  auto jt = it->second.find(room_type);
  if (jt != it->second.end()) return jt->second;
  jt = it->second.find("*");
  return jt == it->second.end() ? "" : jt->second;
}

namespace {
std::string fmt(double v, double scale) {
  if (!std::isfinite(v)) return "n/a";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v * scale);
  return buf;
}
std::string pad(const std::string& s, size_t w) {
  // Width in code points, so "×10²" lines up.
  size_t n = 0;
  for (unsigned char c : s) n += (c & 0xC0) != 0x80;
  return s + std::string(n < w ? w - n : 0, ' ');
}
}  // namespace

std::string format_report(const EvalReport& rep, const std::string& gen_label, const std::string& real_label) {
  std::ostringstream os;
  const size_t wm = 38, wv = 16;
  os << pad("metric (" + rep.room_type + ")", wm) << pad(gen_label, wv) << pad(real_label, wv) << pad("paper", 16)
     << "note\n";
  os << std::string(wm + 2 * wv + 16 + 4, '-') << "\n";
  for (const auto& r : rep.rows) {
    std::string label = r.label + (r.substitute ? " *" : "") + (r.unit.empty() ? "" : " [" + r.unit + "]");
    std::string g = fmt(r.gen, r.scale);
    if (std::isfinite(r.gen_std)) g += " ± " + fmt(r.gen_std, r.scale);
    std::string paper = r.substitute ? "not comparable" : paper_value(r.key, rep.room_type);
    os << pad(label, wm) << pad(g, wv) << pad(fmt(r.real, r.scale), wv) << pad(paper.empty() ? "-" : paper, 16)
       << r.note << "\n";
  }
  os << "* substitute without pretrained weights (docs/design/metrics.md §2, §4): compare only with numbers from this tool.\n";
  os << "paper: CasLayout, with / without floor plan where both are given; (-G) = CasLayout-G.\n";
  return os.str();
}

}  // namespace caslayout::eval
