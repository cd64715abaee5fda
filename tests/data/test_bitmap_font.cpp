#include <catch2/catch.hpp>

#include "data/bitmap_font.h"

using namespace caslayout;
using namespace caslayout::data;

namespace {

Image blank(int w, int h) {
  Image img;
  img.width = w, img.height = h, img.channels = 3;
  img.pixels.assign(static_cast<size_t>(w) * h * 3, 0);
  return img;
}

long lit(const Image& img) {
  long n = 0;
  for (size_t i = 0; i < img.pixels.size(); i += 3) n += img.pixels[i] != 0;
  return n;
}

}  // namespace

TEST_CASE("the font has the glyphs plots need", "[data][font]") {
  for (char c : std::string("0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ .-+%_/():=,"))
    CHECK(has_glyph(c));
  CHECK_FALSE(has_glyph('~'));
  CHECK_FALSE(has_glyph('@'));
}

TEST_CASE("text width: glyph advance without the trailing gap", "[data][font]") {
  CHECK(text_width("", 2) == 0);
  CHECK(text_width("a", 1) == kGlyphWidth);
  CHECK(text_width("ab", 2) == (2 * kGlyphAdvance - 1) * 2);
  CHECK(text_height(2) == 14);
}

TEST_CASE("draw_text: upper-case folding by default, lower case and descenders when mixed", "[data][font]") {
  Image up = blank(40, 20), mixed = blank(40, 20);
  draw_text(&up, 0, 0, "g", 1, {255, 255, 255});
  draw_text(&mixed, 0, 0, "g", 1, {255, 255, 255}, LetterCase::Mixed);
  Image big = blank(40, 20);
  draw_text(&big, 0, 0, "G", 1, {255, 255, 255});
  CHECK(up.pixels == big.pixels);   // the contact sheet's behaviour
  CHECK(up.pixels != mixed.pixels);
  bool below = false;               // the descender of g reaches under the 7-row cell
  for (int c = 0; c < 5; ++c) below = below || mixed.at(kGlyphHeight + 1, c) != 0;
  CHECK(below);
  // Unknown characters are drawn as '?'.
  Image q = blank(40, 20), tilde = blank(40, 20);
  draw_text(&q, 0, 0, "?", 1, {255, 255, 255});
  draw_text(&tilde, 0, 0, "~", 1, {255, 255, 255});
  CHECK(q.pixels == tilde.pixels);
  // Scale 2 draws each font pixel as a 2 x 2 block; clipping at the edge does not crash.
  Image s1 = blank(40, 20), s2 = blank(40, 20);
  draw_text(&s1, 0, 0, "7", 1, {255, 255, 255});
  draw_text(&s2, 0, 0, "7", 2, {255, 255, 255});
  CHECK(lit(s2) == 4 * lit(s1));
  draw_text(&s2, 15, 35, "wide text", 3, {255, 255, 255});
}

TEST_CASE("draw_text_up turns the text a quarter counter-clockwise", "[data][font]") {
  Image flat = blank(20, 20), up = blank(20, 20);
  draw_text(&flat, 0, 0, "L", 1, {255, 255, 255});
  draw_text_up(&up, 19, 0, "L", 1, {255, 255, 255});
  // Pixel (y, x) of the flat text is at (19 - x, y) of the turned one.
  for (int y = 0; y < kGlyphHeight; ++y)
    for (int x = 0; x < kGlyphWidth; ++x) CHECK(flat.at(y, x) == up.at(19 - x, y));
  CHECK(lit(flat) == lit(up));
}
