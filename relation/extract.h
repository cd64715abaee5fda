#pragma once
// Relation extraction for whole rooms: nodes with stable ids, the sparse or dense
// furniture graph (docs/design/relations.md §5-§6) and furniture -> building-element distance
// edges (§4). This is what writes the 3D-Front-Relationship data and what
// compliance re-runs on generated layouts.
#include <string>
#include <vector>

#include "data/layout.h"
#include "relation/extract_geometry.h"
#include "relation/relation_config.h"
#include "relation/relations.h"
#include "relation/sparse.h"

namespace caslayout::relation {

// A room's boxes, validated against the vocabulary once.
struct RoomGeometry {
  std::vector<Box> objects;
  std::vector<int> classes;  // class index of each object
  std::vector<int> order;    // canonical order: class name, then centre x, y, then stored index
  std::vector<int> rank;     // rank[i] = position of object i in `order`
  std::vector<Box> walls, doors, windows;
  bool walls_from_polygon = false;  // the room lists no wall element

  // Throws InputError (naming the room uid and the object) for labels outside the
  // vocabulary and for non-finite or negative box values.
  static RoomGeometry build(const data::Room& room, const ZoneRules& rules);
  const std::vector<Box>& elements(NodeKind k) const;
  // Distance to the nearest wall and which wall (lowest index among ties within
  // 1e-9 m, so the choice survives rounding when the room is turned); -1 if none.
  double nearest_wall(const Box& b, int* wall) const;
};

class RelationExtractor {
 public:
  explicit RelationExtractor(RelationConfig cfg);

  const RelationConfig& config() const { return cfg_; }
  const ZoneRules& rules() const { return rules_; }

  // Furniture nodes in stored order (id "<label>_<k>", k numbering each class in
  // canonical order from 1), then walls, doors and windows ("wall_<k>", ... in
  // stored order).
  std::vector<Node> make_nodes(const data::Room& room, const RoomGeometry& geo) const;

  // The room's relation graph. `instances`, if given, receives the zone instances.
  RelationGraph extract(const data::Room& room, GraphKind kind,
                        std::vector<ZoneInstance>* instances = nullptr) const;

  // The reference B of the unordered furniture pair {i, j} (docs/design/relations.md §5: the
  // anchor if exactly one is an anchor, else the larger footprint; equal footprints
  // are split by where each lies in the other's frame, then by canonical order).
  int reference_of(const RoomGeometry& geo, int i, int j) const;

 private:
  RelationConfig cfg_;
  ZoneRules rules_;
};

}  // namespace caslayout::relation
