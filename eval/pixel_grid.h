#pragma once
// Binary pixel grids and the raster operations the physical metrics need
// (docs/design/metrics.md §6-§7): inclusive polygon filling on integer pixel coordinates (what
// OpenCV's fillPoly does to the PhyScene raster), thick outlines, square erosion,
// 8-connected components in OpenCV's labelling order, and the exact Euclidean
// distance transform. Pixel (row r, col c) has the coordinates (x = c, y = r).
#include <cstdint>
#include <vector>

#include "data/polygon.h"

namespace caslayout::eval {

struct Grid {
  int width = 0, height = 0;
  std::vector<uint8_t> cells;  // row-major, 0 or 1
  Grid() = default;
  Grid(int w, int h, uint8_t fill = 0) : width(w), height(h), cells(size_t(w) * h, fill) {}
  uint8_t& at(int r, int c) { return cells[size_t(r) * width + c]; }
  uint8_t at(int r, int c) const { return cells[size_t(r) * width + c]; }
  long count() const;
};

// Sets to `value` every pixel whose coordinates lie inside the polygon or on its
// boundary (vertices in pixel units, any orientation, clipped to the grid).
void fill_polygon(Grid& g, const data::Polygon& pts, uint8_t value = 1);

// Sets to `value` every pixel within `radius` pixels of an edge of the closed
// polygon: a line of thickness 2·radius drawn along its boundary.
void stroke_polygon(Grid& g, const data::Polygon& pts, double radius, uint8_t value = 1);

// Erosion with a k x k square of ones anchored at (k/2, k/2); pixels outside the
// grid count as set (OpenCV's default border for erosion). k <= 1 copies.
Grid erode_square(const Grid& g, int k);

// 8-connected components of the set pixels. labels[i] = 0 for background, else
// 1..n. Components are numbered in OpenCV's order: by the first 2x2 block (block
// rows top to bottom, blocks left to right) holding one of their pixels.
struct Components {
  int count = 0;
  std::vector<int> labels;  // per pixel
  std::vector<long> sizes;  // sizes[k - 1] = pixels of component k
};
Components connected_components(const Grid& g);

// Squared Euclidean distance (in pixels²) from every pixel to the nearest pixel
// with cell == 0; pixels outside the grid count as 0 when border_blocked.
std::vector<double> squared_distance_to_zero(const Grid& g, bool border_blocked = true);

}  // namespace caslayout::eval
