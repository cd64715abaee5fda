#pragma once
// The network-free scene features behind FD_occ / KID_occ and our SCA classifier
// (docs/design/metrics.md §2, substitute 1): the per-pixel class raster of the top-down view
// (footprints painted in ascending z_top order, so higher surfaces cover lower
// ones, lamps included; ±3.1 m for bedrooms, ±6.2 m for living and dining rooms,
// 256² as the renderer), pooled into per-class occupancy fractions on an 8 x 8
// grid (C·64 values), followed by the per-class object counts (C values).
#include <cstdint>
#include <vector>

#include "data/layout.h"
#include "data/vocab.h"

namespace caslayout::eval {

struct OccupancyOptions {
  int raster = 256;
  int grid = 8;
  double extent = 0;  // half-width in metres; 0 = the room type's render extent
};

// 3.1 for bedrooms, 6.2 for living and dining rooms (docs/design/metrics.md §1).
double render_extent(const std::string& room_type);

// Class index per pixel (row-major, raster x raster; −1 = no furniture), with
// the pixel convention of data/raster.h (+X right, +Y down the image).
std::vector<int16_t> class_raster(const data::Room& room, const data::Vocab& vocab, int raster, double extent);

int occupancy_dims(const data::Vocab& vocab, const OccupancyOptions& opt = {});
std::vector<double> occupancy_features(const data::Room& room, const data::Vocab& vocab,
                                       const OccupancyOptions& opt = {});

// One row per room.
using FeatureMatrix = std::vector<std::vector<double>>;
FeatureMatrix occupancy_features(const std::vector<data::Room>& rooms, const data::Vocab& vocab,
                                 const OccupancyOptions& opt = {});

}  // namespace caslayout::eval
