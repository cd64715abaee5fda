#pragma once
// Triangulation of a simple floor polygon by ear clipping, for the mesh
// exports (floor surface of .obj / .glb) and the ATISS writer (floor_plan_faces).
// Rooms have tens of corners, so the O(n^3) worst case costs nothing.
#include <array>
#include <vector>

#include "data/polygon.h"

namespace caslayout::data {

// Triangles as vertex indices into p, each counter-clockwise in (X, Y) (also
// for a clockwise p, which is walked in reverse). Collinear corners are
// clipped without emitting a zero-area triangle. n vertices give at most n - 2
// triangles whose areas sum to |signed_area(p)| for a simple polygon.
// Requires: p has >= 3 vertices (fewer give no triangles).
std::vector<std::array<int, 3>> triangulate_polygon(const Polygon& p);

}  // namespace caslayout::data
