#pragma once
// Floor-plan rasteriser with the ATISS camera of docs/design/data.md §2.3: a size x size
// mask centred on the room centre with half-width `extent` metres; pixel (row i,
// col j) samples ground X = -extent + (j + 1/2) * 2 extent / size (+X right) and
// Y = -extent + (i + 1/2) * 2 extent / size (+Y = 3D-FRONT +z, down the image).
// A pixel is 255 iff its centre is inside the polygon, else 0.
#include <cstdint>
#include <vector>

#include "data/polygon.h"

namespace caslayout::data {

struct Mask {
  int size = 0;
  std::vector<uint8_t> pixels;  // size * size, row-major, 0 or 255
};

Mask rasterize_floor(const Polygon& floor, int size, double extent);

// ATISS/IS resize of a 256 mask to the model resolution: bilinear resampling
// (half-pixel centres), then threshold at 0.5 (docs/design/data.md §8) -> 0/255.
Mask downsample_mask(const Mask& m, int size);

// Fraction of equal pixels; requires equal sizes.
double mask_agreement(const Mask& a, const Mask& b);

}  // namespace caslayout::data
