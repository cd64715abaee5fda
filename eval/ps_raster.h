#pragma once
// The 256² raster PhyScene's metrics draw on (docs/design/metrics.md §6, `utils/overlap.py`,
// `scripts/eval/walkable_metric.py`): floor vertices around the room centre,
// scale = max(|X|, |Y|) of the vertices + 0.2 m, a point maps to the pixel
// u = int(x / scale · 128) + 128 (Python's int() truncates toward zero), and boxes
// keep PhyScene's rounding: full size 2·int(half / scale · 128) px, corners from
// OpenCV's boxPoints at angle −θ, truncated to integers (np.intp).
#include "data/layout.h"
#include "eval/pixel_grid.h"

namespace caslayout::eval {

struct PsFrame {
  double scale = 1;  // metres from the centre to the image edge
  int size = 256;
  double to_pixel(double metres) const;   // int(m / scale · size/2) + size/2
  int pixels(double metres) const;        // int(m / scale · size/2), a length
};

// Requires a floor polygon (InternalError otherwise: callers skip floorless rooms).
PsFrame ps_frame(const data::Room& room, int size = 256);

// Filled floor polygon (PhyScene fills the floor triangles; their union on
// truncated vertices is the same pixel set).
Grid ps_floor_mask(const data::Room& room, const PsFrame& f);

// The four box corners in pixel units, PhyScene's rounding.
data::Polygon ps_box_corners(const data::Obb& b, const PsFrame& f);

}  // namespace caslayout::eval
