#include "eval/occupancy_features.h"

#include <algorithm>
#include <numeric>

#include "core/error.h"
#include "core/parallel.h"
#include "data/raster.h"
#include "eval/box_geometry.h"
#include "eval/metric_category.h"

namespace caslayout::eval {

double render_extent(const std::string& room_type) { return room_type == "bedroom" ? 3.1 : 6.2; }

std::vector<int16_t> class_raster(const data::Room& room, const data::Vocab& vocab, int raster, double extent) {
  std::vector<int16_t> lab(size_t(raster) * raster, -1);
  std::vector<size_t> order(room.objects.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return room.objects[a].obb.z_top() < room.objects[b].obb.z_top(); });
  for (size_t i : order) {
    const auto& o = room.objects[i];
    int c = vocab.class_index(o.label);
    if (c < 0)
      throw InputError(SourceLoc{room.uid, 0, 0, "objects/" + std::to_string(i) + "/label"},
                       "expected a " + vocab.room_type + " class, found \"" + o.label + "\"");
    data::Mask m = data::rasterize_floor(footprint(o.obb), raster, extent);
    for (size_t k = 0; k < m.pixels.size(); ++k)
      if (m.pixels[k]) lab[k] = int16_t(c);
  }
  return lab;
}

int occupancy_dims(const data::Vocab& vocab, const OccupancyOptions& opt) {
  return vocab.num_classes() * (opt.grid * opt.grid + 1);
}

std::vector<double> occupancy_features(const data::Room& room, const data::Vocab& vocab,
                                       const OccupancyOptions& opt) {
  CL_CHECK(opt.raster % opt.grid == 0, "occupancy raster ", opt.raster, " not a multiple of grid ", opt.grid);
  const double extent = opt.extent > 0 ? opt.extent : render_extent(vocab.room_type);
  const int C = vocab.num_classes(), G = opt.grid, cell = opt.raster / G;
  auto lab = class_raster(room, vocab, opt.raster, extent);
  std::vector<double> f(size_t(occupancy_dims(vocab, opt)), 0.0);
  const double inv = 1.0 / double(cell * cell);
  for (int r = 0; r < opt.raster; ++r)
    for (int col = 0; col < opt.raster; ++col) {
      int c = lab[size_t(r) * opt.raster + col];
      if (c >= 0) f[size_t(c) * G * G + size_t(r / cell) * G + col / cell] += inv;
    }
  auto counts = class_counts(room, vocab);
  for (int c = 0; c < C; ++c) f[size_t(C) * G * G + c] = counts[size_t(c)];
  return f;
}

FeatureMatrix occupancy_features(const std::vector<data::Room>& rooms, const data::Vocab& vocab,
                                 const OccupancyOptions& opt) {
  // Labels are checked up front: an exception must not leave an OpenMP region.
  for (const auto& r : rooms) class_counts(r, vocab);
  FeatureMatrix m(rooms.size());
  parallel_for(int64_t(rooms.size()), 16, [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) m[size_t(i)] = occupancy_features(rooms[size_t(i)], vocab, opt);
  });
  return m;
}

}  // namespace caslayout::eval
