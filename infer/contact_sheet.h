#pragma once
// Contact sheet of a batch of top-down renders: the tiles on a grid, each with
// a caption (the sample uid) under it, upper case, in the 5x7 bitmap font of
// data/bitmap_font.h.
#include <string>
#include <vector>

#include "data/bitmap_font.h"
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

// The font moved to data/bitmap_font.h; these names keep infer:: callers working.
using data::draw_text;
using data::kGlyphAdvance;
using data::kGlyphHeight;
using data::kGlyphWidth;

}  // namespace caslayout::infer
