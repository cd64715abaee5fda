#pragma once
// Top-down render of one room for inspection (docs/design/metrics.md §1, mesh-free
// variant): black background, white floor polygon, walls / doors / windows as
// thick lines, furniture footprints as filled rotated rectangles in the class
// palette, painted in ascending order of their top height, each with its front
// edge drawn darker. Same camera as the floor mask: +X right, +Y (3D-FRONT +z)
// down, half-width `extent` metres around the room centre.
#include <array>
#include <cstdint>
#include <string>

#include "data/image_io.h"
#include "data/layout.h"

namespace caslayout::data {

struct Vocab;

// seaborn hls_palette(n, h=0.01, l=0.6, s=0.65)[i] as 8-bit RGB (docs/design/metrics.md §1).
std::array<uint8_t, 3> palette_color(int i, int n);

struct RenderOptions {
  int size = 256;
  double extent = 0;  // 0: 3.1 m for bedrooms, 6.2 m otherwise
  bool floor = true;
  bool elements = true;
  bool fronts = true;
};

// Element colours (documented in docs/data.md).
constexpr std::array<uint8_t, 3> kWallColor = {128, 128, 128};
constexpr std::array<uint8_t, 3> kDoorColor = {110, 60, 20};
constexpr std::array<uint8_t, 3> kWindowColor = {150, 220, 255};

Image render_room(const Room& room, const Vocab& vocab, const RenderOptions& opt = {});

}  // namespace caslayout::data
