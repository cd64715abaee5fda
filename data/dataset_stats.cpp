#include "data/dataset_stats.h"

#include <algorithm>
#include <limits>

#include "data/vocab.h"

namespace caslayout::data {

DatasetStats compute_stats(const std::vector<Room>& rooms, const Vocab& vocab) {
  DatasetStats s;
  s.object_types = vocab.classes;
  s.class_labels = vocab.classes;
  s.class_labels.push_back("start");
  s.class_labels.push_back("end");
  const double inf = std::numeric_limits<double>::infinity();
  s.bounds_translations = {inf, inf, inf, -inf, -inf, -inf};
  s.bounds_sizes = s.bounds_translations;
  s.bounds_angles = {inf, -inf};
  for (const auto& c : vocab.classes) s.count[c] = 0;
  for (const auto& r : rooms) {
    ++s.rooms;
    s.rooms_per_split[r.split.empty() ? "(none)" : r.split]++;
    s.objects_per_room[r.objects.size()]++;
    s.max_elements = std::max(s.max_elements, r.elements.size());
    for (const auto& e : r.elements) s.elements[element_kind_name(e.kind)]++;
    for (const auto& o : r.objects) {
      ++s.objects;
      s.count[o.label]++;
      double t[3] = {o.obb.cx, o.obb.cz, o.obb.cy};
      double z[3] = {o.obb.hx, o.obb.hz, o.obb.hy};
      for (int k = 0; k < 3; ++k) {
        s.bounds_translations[k] = std::min(s.bounds_translations[k], t[k]);
        s.bounds_translations[k + 3] = std::max(s.bounds_translations[k + 3], t[k]);
        s.bounds_sizes[k] = std::min(s.bounds_sizes[k], z[k]);
        s.bounds_sizes[k + 3] = std::max(s.bounds_sizes[k + 3], z[k]);
      }
      s.bounds_angles[0] = std::min(s.bounds_angles[0], o.obb.theta);
      s.bounds_angles[1] = std::max(s.bounds_angles[1], o.obb.theta);
    }
  }
  if (s.objects == 0) {
    s.bounds_translations = {};
    s.bounds_sizes = {};
    s.bounds_angles = {};
  }
  return s;
}

std::vector<std::pair<std::string, size_t>> classes_by_count(const DatasetStats& s) {
  std::vector<std::pair<std::string, size_t>> v(s.count.begin(), s.count.end());
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  return v;
}

nlohmann::ordered_json stats_to_atiss_json(const DatasetStats& s) {
  using nlohmann::ordered_json;
  ordered_json j;
  j["bounds_translations"] = s.bounds_translations;
  j["bounds_sizes"] = s.bounds_sizes;
  j["bounds_angles"] = s.bounds_angles;
  j["class_labels"] = s.class_labels;
  j["object_types"] = s.object_types;
  auto order = classes_by_count(s);
  ordered_json freq = ordered_json::object(), rank = ordered_json::object(), cnt = ordered_json::object();
  for (size_t i = 0; i < order.size(); ++i) {
    freq[order[i].first] = s.objects ? static_cast<double>(order[i].second) / s.objects : 0.0;
    rank[order[i].first] = i;
    cnt[order[i].first] = order[i].second;
  }
  j["class_frequencies"] = freq;
  j["class_order"] = rank;
  j["count_furniture"] = cnt;
  return j;
}

}  // namespace caslayout::data
