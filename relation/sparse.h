#pragma once
// The sparse-graph rule (docs/design/relations.md §6): zone lists -> per-class zone roles,
// zone instances found by clustering anchors, and the pairs the sparse (or dense)
// graph keeps, each with the categories it keeps them for.
#include <cstdint>
#include <string>
#include <vector>

#include "data/layout.h"
#include "relation/extract_geometry.h"
#include "relation/relation_config.h"

namespace caslayout::relation {

enum class GraphKind { Sparse, Dense };
const char* graph_kind_name(GraphKind k);  // "sparse", "dense"

// The zone lists of a config, indexed by class for fast lookups.
class ZoneRules {
 public:
  explicit ZoneRules(const RelationConfig& cfg);

  int num_classes() const { return int(classes_.size()); }
  const std::string& class_name(int c) const { return classes_[size_t(c)]; }
  // Class index of a label, or -1.
  int class_index(const std::string& label) const;
  int num_zones() const { return int(zones_.size()); }
  const ZoneSpec& zone(int z) const { return zones_[size_t(z)]; }

  bool in_zone(int c, int z) const { return (member_[size_t(c)] >> z) & 1u; }
  bool anchors_zone(int c, int z) const { return (anchor_[size_t(c)] >> z) & 1u; }
  // An anchor of any primary zone (the "transitional" set of the prompts).
  bool is_anchor(int c) const { return anchor_[size_t(c)] != 0; }
  bool is_lamp(int c) const { return lamp_[size_t(c)]; }
  bool lamp_alignment_only() const { return lamp_alignment_only_; }

  // The class-level rule of the prompts, used when there is no geometry (graphs
  // written by users or LLMs): the categories a pair of classes may carry. It equals
  // the instance rule below when every zone occurs at most once in the room.
  uint8_t allowed_categories(int ca, int cb) const;

 private:
  std::vector<std::string> classes_;
  std::vector<ZoneSpec> zones_;
  std::vector<uint32_t> member_, anchor_;  // bit z: class is in / anchors zone z
  std::vector<bool> lamp_;
  bool lamp_alignment_only_ = true;
};

// One zone instance of a room: a cluster of anchors of one primary zone type
// (single linkage at zones.anchor_link_m) plus the members that joined it.
struct ZoneInstance {
  int zone = -1;
  std::vector<int> anchors;  // object indices
  std::vector<int> members;  // object indices, anchors included, ascending
};

// Zone instances of a room. `classes[i]` is the class index of object i and
// `boxes[i]` its box; `order` is the canonical object order (class, then centre x, y)
// that makes the result independent of the stored order.
std::vector<ZoneInstance> find_zone_instances(const ZoneRules& rules,
                                              const std::vector<int>& classes,
                                              const std::vector<Box>& boxes,
                                              const std::vector<int>& order, double anchor_link_m);

// An unordered furniture pair (i < j) kept by a graph rule and its category mask.
struct KeptPair {
  int i = -1, j = -1;
  uint8_t categories = 0;
};

// Pairs of the sparse rule (§6.4 steps 3a-3d) or of the dense graph (§6.5), in
// ascending (i, j) order.
std::vector<KeptPair> kept_pairs(GraphKind kind, const ZoneRules& rules,
                                 const std::vector<int>& classes,
                                 const std::vector<ZoneInstance>& instances);

// Furniture categories (direction, distance, alignment, symmetry) as a mask.
constexpr uint8_t kFurnitureCategories = 0x0F;
constexpr uint8_t kAlignmentOnly = 1u << 2;

}  // namespace caslayout::relation
