#pragma once
// Dataset statistics in the shape of ATISS's dataset_stats.txt (docs/design/data.md §4):
// bounds of translations / half sizes / angles, class frequencies and counts,
// plus objects-per-room and element counts. Bounds use the ATISS axis order
// [x, y_up, z].
#include <array>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "data/layout.h"

namespace caslayout::data {

struct Vocab;

struct DatasetStats {
  size_t rooms = 0, objects = 0;
  std::array<double, 6> bounds_translations{};  // min x y z, max x y z
  std::array<double, 6> bounds_sizes{};
  std::array<double, 2> bounds_angles{};
  std::vector<std::string> class_labels;        // vocabulary classes + "start", "end"
  std::vector<std::string> object_types;        // vocabulary classes
  std::map<std::string, size_t> count;          // class -> objects
  std::map<size_t, size_t> objects_per_room;    // n objects -> rooms
  std::map<std::string, size_t> rooms_per_split;
  std::map<std::string, size_t> elements;       // "wall"/"door"/"window" -> total
  size_t max_elements = 0;
};

DatasetStats compute_stats(const std::vector<Room>& rooms, const Vocab& vocab);
// ATISS key layout (bounds, class_labels, object_types, class_frequencies,
// class_order, count_furniture), classes ordered by count as ATISS does.
nlohmann::ordered_json stats_to_atiss_json(const DatasetStats& s);

// Classes by descending count, ties alphabetical (ATISS's Counter order can
// differ on ties; compare counts, not order).
std::vector<std::pair<std::string, size_t>> classes_by_count(const DatasetStats& s);

}  // namespace caslayout::data
