#include "infer/contact_sheet.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace caslayout::infer {

namespace {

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
