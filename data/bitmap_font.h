#pragma once
// A 5x7 bitmap font of our own, for the text in pictures we write (contact-sheet
// captions, plot titles and tick labels): digits, upper- and lower-case letters,
// space and . , : ; - + _ = % / ( ) [ ] < > * # ! ' ?; any other character is
// drawn as '?'. Lower-case g j p q y and ',' have descenders: up to
// kGlyphDescent rows below the 7-row cell. Each font pixel is drawn as a
// scale x scale block; characters past the image edge are clipped.
#include <array>
#include <cstdint>
#include <string>

#include "data/image_io.h"

namespace caslayout::data {

constexpr int kGlyphWidth = 5, kGlyphHeight = 7, kGlyphAdvance = 6, kGlyphDescent = 2;

enum class LetterCase {
  Upper,  // a-z drawn as A-Z (the contact sheet's captions)
  Mixed,  // a-z drawn with the lower-case glyphs
};

// True if the font has a glyph of its own for c (else it is drawn as '?').
bool has_glyph(char c);

// Draws `text` with the top-left corner of its first cell at (row, col).
// Requires: img is RGB (3 channels).
void draw_text(Image* img, int row, int col, const std::string& text, int scale, const std::array<uint8_t, 3>& rgb,
               LetterCase letters = LetterCase::Upper);

// The same, turned 90 degrees counter-clockwise (reads bottom to top, as a y-axis
// label): the baseline's start is at (bottom_row, left_col), the cell's top faces
// left, so the text covers columns [left_col, left_col + text_height) and rows
// (bottom_row - text_width, bottom_row].
void draw_text_up(Image* img, int bottom_row, int left_col, const std::string& text, int scale,
                  const std::array<uint8_t, 3>& rgb, LetterCase letters = LetterCase::Upper);

// Pixel width of `text` drawn at `scale`: from the first glyph's left edge to the
// last glyph's right edge (no trailing gap); 0 for "".
int text_width(const std::string& text, int scale);
// Pixel height of a line at `scale` without descenders (kGlyphHeight * scale).
inline int text_height(int scale) { return kGlyphHeight * scale; }

}  // namespace caslayout::data
