#pragma once
// Floor-plan polygon geometry in the ground plane (X, Y) = 3D-FRONT (x, z):
// area and orientation, simplicity checks, boundary loops of a triangle mesh,
// collinear-edge merging, and the zero-thickness wall OBBs derived from a floor
// (docs/design/relations.md §4.2).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "data/layout.h"

namespace caslayout::data {

using Vec2 = std::array<double, 2>;
using Polygon = std::vector<Vec2>;

double signed_area(const Polygon& p);  // > 0 counter-clockwise in (X, Y)
// The area centroid; false (c untouched) for fewer than 3 vertices or zero area.
bool area_centroid(const Polygon& p, Vec2* c);
// Axis-aligned bounds: {min_x, min_y, max_x, max_y}. Requires a non-empty polygon.
std::array<double, 4> bounds(const Polygon& p);
bool point_in_polygon(const Polygon& p, double x, double y);  // even-odd rule

// Returns "" if p is a valid simple polygon (>= 3 vertices, finite, non-zero
// area, no repeated consecutive vertex, no two non-adjacent edges touching),
// else a description of the first problem found.
std::string polygon_problem(const Polygon& p);

// Drops repeated consecutive vertices and merges consecutive edges whose
// direction turns by less than max_turn_deg (collinear runs become one edge).
Polygon merge_collinear(const Polygon& p, double max_turn_deg = 1.0);

// Boundary loops of a triangle mesh projected to the ground: vertices closer
// than weld_tol are welded, boundary edges are those used by exactly one
// triangle, chained into closed loops (largest |area| first). `problem` is set
// when the boundary is not a set of closed loops (open or non-manifold).
struct MeshLoops {
  std::vector<Polygon> loops;
  std::string problem;
};
MeshLoops boundary_loops(const std::vector<Vec2>& vertices, const std::vector<std::array<int64_t, 3>>& faces,
                         double weld_tol = 1e-6);

// The outline of the union of a triangle soup, for floors made of overlapping
// meshes (3D-FRONT lays decorative floor pieces over the main floor): the
// triangles are rasterised on a `cell`-metre grid, the largest 4-connected
// region is traced, simplified (Douglas-Peucker, tolerance 1.5 cells), and its
// corners snapped to the nearest mesh vertex within 2 cells. Counter-clockwise.
Polygon union_outline(const std::vector<Vec2>& vertices, const std::vector<std::array<int64_t, 3>>& faces,
                      double cell = 0.01);

// Sum of |area| of the triangles (for checking an exact outline against it).
double triangles_area(const std::vector<Vec2>& vertices, const std::vector<std::array<int64_t, 3>>& faces);

// One wall per polygon edge (p must be counter-clockwise): centre = edge
// midpoint, hx = half length, hy = 0, z from 0 to height, local +y = inward.
std::vector<Element> walls_from_polygon(const Polygon& p, double height);

// Minimum-area enclosing rectangle of a point set (convex hull + rotating
// edges): centre, unit long axis, half extents along it and across it.
struct OrientedRect {
  Vec2 centre{};
  Vec2 axis{1, 0};  // long axis
  double half_length = 0, half_depth = 0;
};
OrientedRect min_area_rect(const std::vector<Vec2>& points);
Polygon convex_hull(std::vector<Vec2> points);

// The yaw theta whose local +y axis v = (sin θ, cos θ) points along (nx, ny).
double yaw_from_front(double nx, double ny);

}  // namespace caslayout::data
