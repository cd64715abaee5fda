#pragma once
// Ground-plane and 3D geometry of upright boxes for the metrics (docs/design/metrics.md §5, §6):
// OBB footprints as convex polygons, Sutherland-Hodgman clipping, the two box IoUs
// (AABB of the OBB's corners, and the exact upright-OBB IoU), and how far a
// footprint leaves a floor polygon.
#include <array>

#include "data/layout.h"
#include "data/polygon.h"

namespace caslayout::eval {

using data::Polygon;
using data::Vec2;

// The four footprint corners of an OBB, counter-clockwise in (X, Y):
// c - a·u - b·v, c + a·u - b·v, c + a·u + b·v, c - a·u + b·v.
Polygon footprint(const data::Obb& b);

// |signed area|.
double polygon_area(const Polygon& p);

// Sutherland-Hodgman: the part of `subject` inside `clip`, which must be convex and
// counter-clockwise. The subject may be any simple polygon (concave floors too):
// the output can then carry zero-width bridges along the clip boundary, but its
// signed area is still the intersection area, which is all the metrics use.
Polygon clip_to_convex(const Polygon& subject, const Polygon& clip);

// Area of (subject ∩ convex clip).
double intersection_area(const Polygon& subject, const Polygon& convex_clip);

// Axis-aligned box of the OBB's 8 corners: {min X, min Y, min Z, max X, max Y, max Z}.
std::array<double, 6> aabb_of(const data::Obb& b);

// IoU of the two AABBs of aabb_of (the DiffuScene-comparable number). 0 when the
// union has no volume.
double iou_aabb(const data::Obb& a, const data::Obb& b);

// Exact IoU of two upright OBBs: footprint intersection by clipping times the
// height-interval overlap, over the union volume. 0 when the union has no volume.
double iou_obb(const data::Obb& a, const data::Obb& b);

// Distance from (x, y) to the closest point of the polygon's boundary.
double distance_to_boundary(const Polygon& p, double x, double y);

}  // namespace caslayout::eval
