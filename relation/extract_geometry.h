#pragma once
// Pairwise relation geometry (docs/design/relations.md §3-§4): everything is measured in the
// reference box B's local frame, so every value is invariant to moving or turning
// the whole room. Pure functions on data::Obb; no graph, no zones.
#include <array>

#include "data/layout.h"
#include "relation/relation_config.h"
#include "relation/relations.h"

namespace caslayout::relation {

// An upright box with its ground-plane frame precomputed (extraction evaluates
// hundreds of pairs per room; cos/sin once per object, not per pair).
struct Box {
  double cx = 0, cy = 0;  // ground centre
  double ux = 1, uy = 0;  // local +x (the object's left)
  double vx = 0, vy = 1;  // local +y (its front)
  double a = 0, b = 0;    // half-extents along u and v
  double z_bot = 0, z_top = 0, cz = 0;
  double theta = 0;
  std::array<std::array<double, 2>, 4> corners{};  // footprint, counter-clockwise in (u, v)

  static Box from_obb(const data::Obb& o);
  double area() const { return 4 * a * b; }
  // Point (x, y) in this box's frame: ((P - c)·u, (P - c)·v).
  std::array<double, 2> to_local(double x, double y) const;
};

// Minimum distance between the two footprints (0 if they intersect). Works for
// zero-thickness boxes (b = 0), i.e. building-element segments.
double footprint_distance(const Box& a, const Box& b);
// Exact distance between two upright boxes: sqrt(d_xy^2 + d_z^2) (§3.2).
double box_distance(const Box& a, const Box& b);

Direction direction_of(const Box& a, const Box& b, const RelationConfig& cfg);
Distance distance_label(double d, double attach_m, double adjacent_m);
Alignment alignment_of(const Box& a, const Box& b, const RelationConfig& cfg);
// The §3.4 tests on boxes plus class/jid equality decided by the caller.
bool mirror_symmetric(const Box& a, const Box& b, const RelationConfig& cfg);
// The §3.4 tests that do not depend on poses: same class, and the same model
// (jid) when both name one and cfg.symmetry.same_jid.
bool same_model(const data::Object& oa, const data::Object& ob, const RelationConfig& cfg);
bool symmetric_objects(const data::Object& oa, const Box& a, const data::Object& ob, const Box& b,
                       const RelationConfig& cfg);

// The furniture relation of category `cat` (not ArchDistance) for the ordered pair
// A -> B: a value code, 0 = None.
int furniture_value(const data::Object& oa, const Box& a, const data::Object& ob, const Box& b,
                    Category cat, const RelationConfig& cfg);

// A building element as a zero-thickness box; and walls from floor-polygon edge k
// (vertex k to vertex k+1), for rooms that list no wall element.
Box element_box(const data::Element& e);
Box polygon_edge_box(const std::vector<std::array<double, 2>>& polygon, size_t k);

}  // namespace caslayout::relation
