#include "infer/contact_sheet.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/error.h"

namespace caslayout::infer {

namespace {

// Each glyph: 7 rows, bit 4 = leftmost of the 5 columns.
using Glyph = std::array<uint8_t, 7>;

const Glyph& glyph(char c) {
  static const Glyph kDigits[10] = {
      {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}, {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E},
      {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}, {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E},
      {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}, {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E},
      {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08},
      {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}, {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}};
  static const Glyph kLetters[26] = {
      {0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}, {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E},  // A B
      {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}, {0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C},  // C D
      {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}, {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10},  // E F
      {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}, {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11},  // G H
      {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}, {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C},  // I J
      {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}, {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F},  // K L
      {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}, {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11},  // M N
      {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}, {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10},  // O P
      {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D}, {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11},  // Q R
      {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}, {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04},  // S T
      {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}, {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04},  // U V
      {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A}, {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11},  // W X
      {0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F}}; // Y Z
  static const Glyph kSpace = {0, 0, 0, 0, 0, 0, 0};
  static const Glyph kDash = {0, 0, 0, 0x1F, 0, 0, 0};
  static const Glyph kUnderscore = {0, 0, 0, 0, 0, 0, 0x1F};
  static const Glyph kHash = {0x0A, 0x0A, 0x1F, 0x0A, 0x1F, 0x0A, 0x0A};
  static const Glyph kDot = {0, 0, 0, 0, 0, 0x0C, 0x0C};
  static const Glyph kColon = {0, 0x0C, 0x0C, 0, 0x0C, 0x0C, 0};
  static const Glyph kSlash = {0x01, 0x01, 0x02, 0x04, 0x08, 0x10, 0x10};
  static const Glyph kOpen = {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02};
  static const Glyph kClose = {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08};
  static const Glyph kPlus = {0, 0x04, 0x04, 0x1F, 0x04, 0x04, 0};
  static const Glyph kQuestion = {0x0E, 0x11, 0x01, 0x02, 0x04, 0, 0x04};
  if (c >= '0' && c <= '9') return kDigits[c - '0'];
  if (c >= 'A' && c <= 'Z') return kLetters[c - 'A'];
  if (c >= 'a' && c <= 'z') return kLetters[c - 'a'];
  switch (c) {
    case ' ': return kSpace;
    case '-': return kDash;
    case '_': return kUnderscore;
    case '#': return kHash;
    case '.': return kDot;
    case ':': return kColon;
    case '/': return kSlash;
    case '(': return kOpen;
    case ')': return kClose;
    case '+': return kPlus;
    default: return kQuestion;
  }
}

// Splits a caption into at most `lines` lines of `width` characters; when it
// does not fit, the end is kept (uids end in "#<k>", the part that differs).
std::vector<std::string> wrap_caption(const std::string& s, int width, int lines) {
  std::vector<std::string> out;
  if (width <= 0 || lines <= 0) return out;
  const size_t cap = static_cast<size_t>(width) * lines;
  std::string t = s.size() <= cap ? s : ".." + s.substr(s.size() - (cap - 2));
  for (size_t i = 0; i < t.size(); i += width) out.push_back(t.substr(i, width));
  return out;
}

}  // namespace

void draw_text(data::Image* img, int row, int col, const std::string& text, int scale,
               const std::array<uint8_t, 3>& rgb) {
  CL_CHECK(img->channels == 3, "draw_text needs an RGB image");
  for (size_t k = 0; k < text.size(); ++k) {
    const Glyph& g = glyph(text[k]);
    const int x0 = col + static_cast<int>(k) * kGlyphAdvance * scale;
    for (int gr = 0; gr < kGlyphHeight; ++gr)
      for (int gc = 0; gc < kGlyphWidth; ++gc) {
        if (!(g[gr] & (0x10 >> gc))) continue;
        for (int dy = 0; dy < scale; ++dy)
          for (int dx = 0; dx < scale; ++dx) {
            int r = row + gr * scale + dy, c = x0 + gc * scale + dx;
            if (r < 0 || c < 0 || r >= img->height || c >= img->width) continue;
            uint8_t* p = &img->pixels[(static_cast<size_t>(r) * img->width + c) * 3];
            p[0] = rgb[0], p[1] = rgb[1], p[2] = rgb[2];
          }
      }
  }
}

data::Image contact_sheet(const std::vector<data::Image>& tiles, const std::vector<std::string>& captions,
                          const ContactSheetOptions& opt) {
  CL_CHECK(!tiles.empty() && captions.size() == tiles.size(), "contact_sheet: ", tiles.size(), " tiles, ",
           captions.size(), " captions");
  const int tw = tiles[0].width, th = tiles[0].height;
  for (const auto& t : tiles)
    CL_CHECK(t.width == tw && t.height == th && t.channels == 3, "contact_sheet: tiles differ in size or channels");
  const int n = static_cast<int>(tiles.size());
  const int cols = opt.columns > 0 ? std::min(opt.columns, n) : static_cast<int>(std::ceil(std::sqrt(n)));
  const int rows = (n + cols - 1) / cols;
  const int scale = tw >= 384 ? 2 : 1;
  const int line_h = (kGlyphHeight + 2) * scale;
  const int cap_h = opt.caption_lines * line_h + 2;
  const int cell_w = tw + opt.gap, cell_h = th + cap_h + opt.gap;
  data::Image sheet;
  sheet.width = opt.gap + cols * cell_w;
  sheet.height = opt.gap + rows * cell_h;
  sheet.channels = 3;
  sheet.pixels.assign(static_cast<size_t>(sheet.width) * sheet.height * 3, 40);  // dark grey background
  const int chars = tw / (kGlyphAdvance * scale);
  for (int i = 0; i < n; ++i) {
    const int r0 = opt.gap + (i / cols) * cell_h, c0 = opt.gap + (i % cols) * cell_w;
    for (int r = 0; r < th; ++r)
      std::copy_n(&tiles[i].pixels[static_cast<size_t>(r) * tw * 3], static_cast<size_t>(tw) * 3,
                  &sheet.pixels[(static_cast<size_t>(r0 + r) * sheet.width + c0) * 3]);
    auto lines = wrap_caption(captions[i], chars, opt.caption_lines);
    for (size_t l = 0; l < lines.size(); ++l)
      draw_text(&sheet, r0 + th + 2 + static_cast<int>(l) * line_h, c0, lines[l], scale, {235, 235, 235});
  }
  return sheet;
}

}  // namespace caslayout::infer
