#pragma once
// Contact sheet of a batch of top-down renders: the tiles on a grid, each with
// a caption (the sample uid) under it in a 5x7 bitmap font of our own. The
// font has digits, letters (lower case is drawn upper case) and - _ # . : / ( ) +;
// any other character is drawn as '?'.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "data/image_io.h"

namespace caslayout::infer {

struct ContactSheetOptions {
  int columns = 0;  // 0: ceil(sqrt(n))
  int gap = 4;      // pixels between tiles and around the sheet
  int caption_lines = 2;  // a longer caption keeps its end, after "..", which holds the sample index
};

// Requires: tiles are non-empty, all RGB (3 channels) and the same size;
// captions.size() == tiles.size().
data::Image contact_sheet(const std::vector<data::Image>& tiles, const std::vector<std::string>& captions,
                          const ContactSheetOptions& opt = {});

// Draws `text` with its top-left corner at (row, col), each font pixel a
// scale x scale block; characters past the image edge are clipped.
void draw_text(data::Image* img, int row, int col, const std::string& text, int scale,
               const std::array<uint8_t, 3>& rgb);
constexpr int kGlyphWidth = 5, kGlyphHeight = 7, kGlyphAdvance = 6;

}  // namespace caslayout::infer
