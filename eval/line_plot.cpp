#include "eval/line_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/error.h"
#include "data/bitmap_font.h"

namespace caslayout::eval {

namespace {

constexpr Rgb kWhite = {255, 255, 255};
constexpr Rgb kGrid = {232, 232, 232};
constexpr Rgb kFrame = {110, 110, 110};
constexpr Rgb kText = {30, 30, 30};
constexpr Rgb kTickText = {70, 70, 70};
constexpr Rgb kLegendBorder = {170, 170, 170};
constexpr Rgb kNoData = {150, 150, 150};
constexpr Rgb kFigureBackground = {238, 238, 238};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kPad = 6;         // pixels between the panel edge and its outermost text
constexpr int kTickLength = 4;  // tick marks outside the frame

// Layout of one panel's text at font scale s.
struct Metrics {
  int s, ch, desc, adv;
  explicit Metrics(int scale)
      : s(scale), ch(data::kGlyphHeight * scale), desc(data::kGlyphDescent * scale), adv(data::kGlyphAdvance * scale) {}
};

std::string trim_fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

// 10^e as the double nearest to the decimal value.
double pow10i(int e) { return e >= 0 ? std::pow(10.0, e) : 1.0 / std::pow(10.0, -e); }

// Ticks of a log axis; *step = 0 for 1-2-5 ticks, else the spacing of the linear fallback.
std::vector<double> log_ticks_impl(double lo, double hi, double* step) {
  *step = 0;
  std::vector<double> out;
  const int d0 = static_cast<int>(std::ceil(std::log10(lo) - 1e-9));
  const int d1 = static_cast<int>(std::floor(std::log10(hi) + 1e-9));
  const int decades = d1 - d0 + 1;
  if (decades >= 3) {
    const int every = (decades + 5) / 6;  // at most ~6 labelled decades
    for (int d = d0; d <= d1; ++d)
      if (d % every == 0) out.push_back(pow10i(d));
    if (out.size() >= 2) return out;
    out.clear();
  }
  const int e0 = static_cast<int>(std::floor(std::log10(lo))), e1 = static_cast<int>(std::ceil(std::log10(hi)));
  for (int e = e0; e <= e1; ++e)
    for (int m : {1, 2, 5}) {
      const double v = e >= 0 ? m * pow10i(e) : m / pow10i(-e);
      if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) out.push_back(v);
    }
  if (out.size() >= 2) return out;
  *step = nice_step(hi - lo, 4);
  return nice_ticks(lo, hi, 4);
}

struct Canvas {
  data::Image* img;
  int x0, y0, x1, y1;  // clip rectangle: columns [x0, x1), rows [y0, y1)
  void put(int r, int c, const Rgb& rgb) const {
    if (r < y0 || c < x0 || r >= y1 || c >= x1) return;
    uint8_t* p = &img->pixels[(static_cast<size_t>(r) * img->width + c) * 3];
    p[0] = rgb[0], p[1] = rgb[1], p[2] = rgb[2];
  }
  // A t x t square brush centred on (r, c): offsets -(t/2) .. (t-1)/2.
  void brush(int r, int c, int t, const Rgb& rgb) const {
    for (int dr = -(t / 2); dr <= (t - 1) / 2; ++dr)
      for (int dc = -(t / 2); dc <= (t - 1) / 2; ++dc) put(r + dr, c + dc, rgb);
  }
  void fill(int r0, int c0, int r1, int c1, const Rgb& rgb) const {  // rows [r0, r1), cols [c0, c1)
    for (int r = r0; r < r1; ++r)
      for (int c = c0; c < c1; ++c) put(r, c, rgb);
  }
  void rect(int r0, int c0, int r1, int c1, const Rgb& rgb) const {  // 1-px outline, inclusive corners
    for (int c = c0; c <= c1; ++c) put(r0, c, rgb), put(r1, c, rgb);
    for (int r = r0; r <= r1; ++r) put(r, c0, rgb), put(r, c1, rgb);
  }
  // Segment between fractional pixel positions, t pixels thick across its major
  // axis: at every whole step along that axis the pixels within t/2 of the exact
  // line. Clipped to the canvas first (Liang-Barsky), so far-away points cost nothing.
  void line(double ca, double ra, double cb, double rb, int t, const Rgb& rgb) const {
    double u0 = 0, u1 = 1;
    const double dc = cb - ca, dr = rb - ra;
    const double lo_c = x0 - t - 1.0, hi_c = x1 + t + 0.0, lo_r = y0 - t - 1.0, hi_r = y1 + t + 0.0;
    auto clip = [&](double p, double q) {
      if (p == 0) return q >= 0;
      const double u = q / p;
      if (p < 0) {
        if (u > u1) return false;
        u0 = std::max(u0, u);
      } else {
        if (u < u0) return false;
        u1 = std::min(u1, u);
      }
      return true;
    };
    if (!clip(-dc, ca - lo_c) || !clip(dc, hi_c - ca) || !clip(-dr, ra - lo_r) || !clip(dr, hi_r - ra)) return;
    const double c0 = ca + u0 * dc, r0 = ra + u0 * dr, c1 = ca + u1 * dc, r1 = ra + u1 * dr;
    const double half = t / 2.0;
    const bool x_major = std::fabs(c1 - c0) >= std::fabs(r1 - r0);
    // (a, b): major, minor coordinates of the two ends.
    double a0 = x_major ? c0 : r0, b0 = x_major ? r0 : c0, a1 = x_major ? c1 : r1, b1 = x_major ? r1 : c1;
    if (a0 > a1) std::swap(a0, a1), std::swap(b0, b1);
    const double b_lo = std::min(b0, b1), b_hi = std::max(b0, b1);
    for (long a = std::lround(a0); a <= std::lround(a1); ++a) {
      const double b = a1 > a0 ? std::clamp(b0 + (b1 - b0) * (a - a0) / (a1 - a0), b_lo, b_hi) : b0;
      for (long k = static_cast<long>(std::ceil(b - half)); k <= static_cast<long>(std::floor(b + half)); ++k)
        x_major ? put(static_cast<int>(k), static_cast<int>(a), rgb) : put(static_cast<int>(a), static_cast<int>(k), rgb);
    }
  }
};

bool is_ink(const data::Image& img, int r, int c) {
  const uint8_t* p = &img.pixels[(static_cast<size_t>(r) * img.width + c) * 3];
  const bool white = p[0] == kWhite[0] && p[1] == kWhite[1] && p[2] == kWhite[2];
  const bool grid = p[0] == kGrid[0] && p[1] == kGrid[1] && p[2] == kGrid[2];
  return !white && !grid;
}

// Finite points of a series usable on this axis (log: y > 0).
bool usable(double x, double y, bool log_y) {
  return std::isfinite(x) && std::isfinite(y) && (!log_y || y > 0);
}

void range_with_margin(double lo, double hi, bool log, double margin, double* out_lo, double* out_hi) {
  if (log) {
    double a = std::log10(lo), b = std::log10(hi);
    if (b - a < 1e-9) a -= std::log10(1.5), b += std::log10(1.5);
    const double m = (b - a) * margin;
    *out_lo = std::pow(10.0, a - m), *out_hi = std::pow(10.0, b + m);
    return;
  }
  if (hi - lo <= 1e-12 * std::max(1.0, std::fabs(hi))) {
    const double half = lo != 0 ? std::fabs(lo) * 0.1 : 1.0;
    lo -= half, hi += half;
  }
  const double m = (hi - lo) * margin;
  *out_lo = lo - m, *out_hi = hi + m;
}

std::vector<std::string> labels_for(const std::vector<double>& ticks, double step) {
  std::vector<std::string> out;
  for (double v : ticks) out.push_back(format_tick(v, step));
  return out;
}

int max_width(const std::vector<std::string>& labels, int scale) {
  int w = 0;
  for (const auto& l : labels) w = std::max(w, data::text_width(l, scale));
  return w;
}

}  // namespace

Rgb palette_color(int i) {
  static const Rgb kPalette[] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44},   {214, 39, 40},   {148, 103, 189},
                                 {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
  const int n = static_cast<int>(sizeof kPalette / sizeof kPalette[0]);
  return kPalette[((i % n) + n) % n];
}

Rgb lighten(const Rgb& c, double amount) {
  Rgb out;
  for (int k = 0; k < 3; ++k) out[k] = static_cast<uint8_t>(std::lround(c[k] + (255 - c[k]) * amount));
  return out;
}

double nice_step(double span, int target) {
  const double raw = std::fabs(span) / std::max(target, 1);
  if (!(raw > 0) || !std::isfinite(raw)) return 1;
  const int e = static_cast<int>(std::floor(std::log10(raw)));
  const double r = raw / pow10i(e);
  const int nice = r < 1.5 ? 1 : r < 3 ? 2 : r < 7 ? 5 : 10;
  return e >= 0 ? nice * pow10i(e) : nice / pow10i(-e);
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  CL_CHECK(lo < hi, "nice_ticks: empty range [", lo, ", ", hi, "]");
  const double step = nice_step(hi - lo, target);
  // step = nice * 10^e; the ticks k * nice / 10^-e are the doubles nearest to the decimal values.
  const int e = static_cast<int>(std::floor(std::log10(step) + 1e-9));
  const double nice = std::round(step / pow10i(e));
  const int64_t k0 = static_cast<int64_t>(std::ceil(lo / step - 1e-9));
  const int64_t k1 = static_cast<int64_t>(std::floor(hi / step + 1e-9));
  std::vector<double> out;
  for (int64_t k = k0; k <= k1 && out.size() < 1000; ++k)
    out.push_back(e >= 0 ? static_cast<double>(k) * nice * pow10i(e) : static_cast<double>(k) * nice / pow10i(-e));
  return out;
}

std::vector<double> log_ticks(double lo, double hi) {
  CL_CHECK(lo > 0 && lo < hi, "log_ticks: bad range [", lo, ", ", hi, "]");
  double step = 0;
  return log_ticks_impl(lo, hi, &step);
}

std::string format_tick(double v, double step) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  step = std::fabs(step);
  const double a = std::fabs(v);
  if (a == 0 || (step > 0 && a < step * 1e-6)) return "0";
  // Decimals of v / unit: enough to tell ticks `step` apart, or three significant digits.
  auto decimals = [&](double unit) {
    const double x = step > 0 ? step / unit : a / unit;
    const int d = -static_cast<int>(std::floor(std::log10(x) + 1e-9)) + (step > 0 ? 0 : 2);
    return std::clamp(d, 0, 9);
  };
  if (a >= 1e3 && a < 1e15) {
    static const struct {
      double unit;
      const char* suffix;
    } kUnits[] = {{1e12, "T"}, {1e9, "G"}, {1e6, "M"}, {1e3, "k"}};
    for (const auto& u : kUnits)
      if (a >= u.unit) return trim_fixed(v / u.unit, decimals(u.unit)) + u.suffix;
  }
  if (a >= 0.01 && a < 1e3) return trim_fixed(v, decimals(1));
  int e = static_cast<int>(std::floor(std::log10(a) + 1e-12));
  const int d = std::min(decimals(pow10i(e)), 4);
  double m = v / pow10i(e);
  if (std::fabs(std::stod(trim_fixed(m, d))) >= 10) ++e, m = v / pow10i(e);
  return trim_fixed(m, d) + "e" + std::to_string(e);
}

double PanelAxes::col(double x) const { return left + (x - x_lo) / (x_hi - x_lo) * (right - 1 - left); }

double PanelAxes::row(double y) const {
  const double f = log_y ? (std::log10(y) - std::log10(y_lo)) / (std::log10(y_hi) - std::log10(y_lo))
                         : (y - y_lo) / (y_hi - y_lo);
  return (bottom - 1) - f * (bottom - 1 - top);
}

PanelAxes panel_axes(const Panel& p, const PlotStyle& style) {
  const Metrics m(style.font_scale);
  PanelAxes ax;
  // Log only when everything that sets the range is positive.
  bool log_y = p.log_y;
  for (const auto& s : p.series) {
    CL_CHECK(s.x.size() == s.y.size(), "series \"", s.name, "\": ", s.x.size(), " x values, ", s.y.size(), " y values");
    if (!s.in_range) continue;
    for (size_t i = 0; i < s.x.size(); ++i)
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i]) && s.y[i] <= 0) log_y = false;
  }
  for (const auto& r : p.refs)
    if (std::isfinite(r.y) && r.y <= 0) log_y = false;
  // Ranges from the in-range series (all series when none of those has a point), and the refs.
  double x_lo = HUGE_VAL, x_hi = -HUGE_VAL, y_lo = HUGE_VAL, y_hi = -HUGE_VAL;
  for (int pass = 0; pass < 2 && !(x_lo <= x_hi); ++pass)
    for (const auto& s : p.series) {
      if (pass == 0 && !s.in_range) continue;
      for (size_t i = 0; i < s.x.size(); ++i) {
        if (!usable(s.x[i], s.y[i], log_y)) continue;
        x_lo = std::min(x_lo, s.x[i]), x_hi = std::max(x_hi, s.x[i]);
        y_lo = std::min(y_lo, s.y[i]), y_hi = std::max(y_hi, s.y[i]);
      }
    }
  ax.empty = !(x_lo <= x_hi);
  ax.log_y = log_y && !ax.empty;

  const int x_label_h = p.x_label.empty() ? 0 : m.ch + m.desc + 4;
  const int y_label_w = p.y_label.empty() ? 0 : m.ch + m.desc + 4;
  ax.top = kPad + m.ch + m.desc + 6;
  ax.bottom = style.panel_height - (kPad + x_label_h + m.ch + 3 + kTickLength);
  if (ax.empty) {
    ax.left = kPad + y_label_w + 4 * m.adv;
    ax.right = style.panel_width - 2 * kPad;
    return ax;
  }
  for (const auto& r : p.refs)
    if (std::isfinite(r.y)) y_lo = std::min(y_lo, r.y), y_hi = std::max(y_hi, r.y);
  range_with_margin(y_lo, y_hi, ax.log_y, 0.05, &ax.y_lo, &ax.y_hi);
  if (x_hi - x_lo <= 1e-12 * std::max(1.0, std::fabs(x_hi))) {
    const double half = std::max(std::fabs(x_lo) * 0.05, 0.5);
    x_lo -= half, x_hi += half;
  }
  const double xm = (x_hi - x_lo) * 0.02;
  ax.x_lo = x_lo - xm, ax.x_hi = x_hi + xm;

  double y_step = 0;
  if (ax.log_y) {
    ax.y_ticks = log_ticks_impl(ax.y_lo, ax.y_hi, &y_step);
  } else {
    y_step = nice_step(ax.y_hi - ax.y_lo, 5);
    ax.y_ticks = nice_ticks(ax.y_lo, ax.y_hi, 5);
  }
  ax.y_labels = labels_for(ax.y_ticks, y_step);
  ax.left = kPad + y_label_w + max_width(ax.y_labels, m.s) + 3 + kTickLength;
  // x ticks: as many as fit with a label's width of room between neighbours.
  const int approx_w = style.panel_width - ax.left - 2 * kPad;
  for (int target = 6; target >= 1; --target) {
    double step = nice_step(ax.x_hi - ax.x_lo, target);
    if (p.integer_x && step < 1) {
      step = 1;
      ax.x_ticks.clear();
      for (double x = std::ceil(ax.x_lo); x <= ax.x_hi; ++x) ax.x_ticks.push_back(x);
    } else {
      ax.x_ticks = nice_ticks(ax.x_lo, ax.x_hi, target);
    }
    ax.x_labels = labels_for(ax.x_ticks, step);
    const double px_per_tick = approx_w * step / (ax.x_hi - ax.x_lo);
    if (px_per_tick >= max_width(ax.x_labels, m.s) + 2 * m.adv) break;
  }
  const int last_half = ax.x_labels.empty() ? 0 : data::text_width(ax.x_labels.back(), m.s) / 2;
  ax.right = style.panel_width - std::max(2 * kPad, last_half + 2);
  return ax;
}

data::Image render_panel(const Panel& p, const PlotStyle& style) {
  const Metrics m(style.font_scale);
  const PanelAxes ax = panel_axes(p, style);
  data::Image img;
  img.width = style.panel_width, img.height = style.panel_height, img.channels = 3;
  img.pixels.assign(static_cast<size_t>(img.width) * img.height * 3, 255);
  const Canvas all{&img, 0, 0, img.width, img.height};
  const Canvas plot{&img, ax.left, ax.top, ax.right, ax.bottom};
  const auto letters = data::LetterCase::Mixed;

  // Title, centred (left-aligned when it does not fit).
  const int title_w = data::text_width(p.title, m.s);
  const int title_col = title_w <= img.width - 2 * kPad ? (img.width - title_w) / 2 : kPad;
  data::draw_text(&img, kPad, title_col, p.title, m.s, kText, letters);
  if (!p.x_label.empty()) {
    const int w = data::text_width(p.x_label, m.s);
    data::draw_text(&img, img.height - kPad - m.ch - m.desc, (ax.left + ax.right - w) / 2, p.x_label, m.s, kText,
                    letters);
  }
  if (!p.y_label.empty()) {
    const int w = data::text_width(p.y_label, m.s);
    data::draw_text_up(&img, (ax.top + ax.bottom + w) / 2, kPad, p.y_label, m.s, kText, letters);
  }
  if (ax.empty) {
    all.rect(ax.top - 1, ax.left - 1, ax.bottom, ax.right, kFrame);
    const std::string msg = "no data";
    data::draw_text(&img, (ax.top + ax.bottom - m.ch) / 2, (ax.left + ax.right - data::text_width(msg, m.s)) / 2, msg,
                    m.s, kNoData, letters);
    return img;
  }

  // Grid and ticks.
  for (size_t i = 0; i < ax.y_ticks.size(); ++i) {
    const int r = static_cast<int>(std::lround(ax.row(ax.y_ticks[i])));
    for (int c = ax.left; c < ax.right; ++c) plot.put(r, c, kGrid);
    for (int c = ax.left - 1 - kTickLength; c < ax.left - 1; ++c) all.put(r, c, kFrame);
    const int w = data::text_width(ax.y_labels[i], m.s);
    data::draw_text(&img, r - m.ch / 2, ax.left - 1 - kTickLength - 3 - w, ax.y_labels[i], m.s, kTickText, letters);
  }
  for (size_t i = 0; i < ax.x_ticks.size(); ++i) {
    const int c = static_cast<int>(std::lround(ax.col(ax.x_ticks[i])));
    for (int r = ax.top; r < ax.bottom; ++r) plot.put(r, c, kGrid);
    for (int r = ax.bottom + 1; r <= ax.bottom + kTickLength; ++r) all.put(r, c, kFrame);
    const int w = data::text_width(ax.x_labels[i], m.s);
    data::draw_text(&img, ax.bottom + 1 + kTickLength + 3, c - w / 2, ax.x_labels[i], m.s, kTickText, letters);
  }

  // Reference lines: dashed, under the series.
  std::vector<int> ref_rows;
  for (const auto& ref : p.refs) {
    if (!std::isfinite(ref.y) || (ax.log_y && ref.y <= 0)) {
      ref_rows.push_back(-1);
      continue;
    }
    const int r = static_cast<int>(std::lround(ax.row(ref.y)));
    ref_rows.push_back(r);
    for (int c = ax.left; c < ax.right; ++c)
      if ((c - ax.left) % 10 < 6) plot.brush(r, c, 2, ref.color);
  }

  // Series: a line through consecutive finite points; a point with no finite
  // neighbour (or every point, with markers) gets a square dot.
  for (const auto& s : p.series) {
    const size_t n = s.x.size();
    auto ok = [&](size_t i) { return usable(s.x[i], s.y[i], ax.log_y); };
    for (size_t i = 0; i < n; ++i) {
      if (!ok(i)) continue;
      const double c = ax.col(s.x[i]), r = ax.row(s.y[i]);
      if (i + 1 < n && ok(i + 1)) plot.line(c, r, ax.col(s.x[i + 1]), ax.row(s.y[i + 1]), s.thickness, s.color);
      const bool alone = !(i > 0 && ok(i - 1)) && !(i + 1 < n && ok(i + 1));
      if ((alone || s.markers) && std::fabs(c) < 1e6 && std::fabs(r) < 1e6)
        plot.brush(static_cast<int>(std::lround(r)), static_cast<int>(std::lround(c)), s.thickness + 3, s.color);
    }
  }

  // Reference labels next to their line: above or below it, at its right or left
  // end, wherever they cover the least of the series.
  auto ink_in = [&](int r0, int c0, int r1, int c1) {  // rows [r0, r1), cols [c0, c1), clipped to the image
    long ink = 0;
    for (int r = std::max(r0, 0); r < std::min(r1, img.height); ++r)
      for (int c = std::max(c0, 0); c < std::min(c1, img.width); ++c) ink += is_ink(img, r, c);
    return ink;
  };
  for (size_t k = 0; k < p.refs.size(); ++k) {
    if (ref_rows[k] < 0 || p.refs[k].label.empty()) continue;
    const int w = data::text_width(p.refs[k].label, m.s), r = ref_rows[k];
    const int rows[2] = {r - 3 - m.ch, r + 4}, cols[2] = {ax.right - 4 - w, ax.left + 4};
    int best_r = rows[0] >= ax.top + 2 ? rows[0] : rows[1], best_c = cols[0];
    long best_ink = -1;
    for (int cc : cols)
      for (int rr : rows) {
        if (rr < ax.top + 2 || rr + m.ch > ax.bottom - 2) continue;
        const long ink = ink_in(rr, cc - 2, rr + m.ch, cc + w + 2);
        if (best_ink < 0 || ink < best_ink) best_r = rr, best_c = cc, best_ink = ink;
      }
    data::draw_text(&img, best_r, best_c, p.refs[k].label, m.s, p.refs[k].color, letters);
  }

  // Legend in the plot corner that covers the least ink.
  std::vector<const Series*> entries;
  for (const auto& s : p.series)
    if (!s.name.empty()) entries.push_back(&s);
  if (!entries.empty()) {
    const int swatch = 5 * m.s + 6, row_h = m.ch + m.desc + 2;
    int text_w = 0;
    for (const auto* s : entries) text_w = std::max(text_w, data::text_width(s->name, m.s));
    const int bw = 6 + swatch + 6 + text_w + 6, bh = 4 + static_cast<int>(entries.size()) * row_h + 2;
    const int inset = 4;
    const int cand[4][2] = {{ax.top + inset, ax.right - inset - bw},
                            {ax.top + inset, ax.left + inset},
                            {ax.bottom - inset - bh, ax.right - inset - bw},
                            {ax.bottom - inset - bh, ax.left + inset}};
    int best = 0;
    long best_ink = -1;
    for (int k = 0; k < 4; ++k) {
      const long ink = ink_in(cand[k][0], cand[k][1], cand[k][0] + bh, cand[k][1] + bw);
      if (best_ink < 0 || ink < best_ink) best = k, best_ink = ink;
    }
    const int r0 = cand[best][0], c0 = cand[best][1];
    plot.fill(r0, c0, r0 + bh, c0 + bw, kWhite);
    plot.rect(r0, c0, r0 + bh - 1, c0 + bw - 1, kLegendBorder);
    for (size_t k = 0; k < entries.size(); ++k) {
      const Series& s = *entries[k];
      const int tr = r0 + 4 + static_cast<int>(k) * row_h, mid = tr + m.ch / 2;
      plot.line(c0 + 6, mid, c0 + 6 + swatch - 1, mid, std::max(s.thickness, 2), s.color);
      if (s.markers) plot.brush(mid, c0 + 6 + swatch / 2, s.thickness + 3, s.color);
      data::draw_text(&img, tr, c0 + 6 + swatch + 6, s.name, m.s, kText, letters);
    }
  }
  all.rect(ax.top - 1, ax.left - 1, ax.bottom, ax.right, kFrame);
  return img;
}

namespace {
int figure_title_height(const std::string& title, const PlotStyle& style) {
  const Metrics m(style.font_scale);
  return title.empty() ? 0 : m.ch + m.desc + style.gap;
}
}  // namespace

std::array<int, 2> figure_panel_origin(size_t i, const std::string& title, const PlotStyle& style) {
  const int cols = std::max(style.columns, 1);
  const int r = static_cast<int>(i) / cols, c = static_cast<int>(i) % cols;
  return {style.gap + figure_title_height(title, style) + r * (style.panel_height + style.gap),
          style.gap + c * (style.panel_width + style.gap)};
}

data::Image render_figure(const std::vector<Panel>& panels, const std::string& title, const PlotStyle& style) {
  const Metrics m(style.font_scale);
  const int n = static_cast<int>(panels.size());
  const int cols = std::max(1, std::min(std::max(style.columns, 1), n));
  const int rows = (n + cols - 1) / cols;
  data::Image fig;
  fig.channels = 3;
  fig.width = style.gap + cols * (style.panel_width + style.gap);
  fig.height = style.gap + figure_title_height(title, style) + rows * (style.panel_height + style.gap);
  fig.pixels.assign(static_cast<size_t>(fig.width) * fig.height * 3, 0);
  const Canvas all{&fig, 0, 0, fig.width, fig.height};
  all.fill(0, 0, fig.height, fig.width, kFigureBackground);
  if (!title.empty()) data::draw_text(&fig, style.gap, style.gap, title, m.s, kText, data::LetterCase::Mixed);
  for (int i = 0; i < n; ++i) {
    const data::Image tile = render_panel(panels[static_cast<size_t>(i)], style);
    const auto [r0, c0] = figure_panel_origin(static_cast<size_t>(i), title, style);
    for (int r = 0; r < tile.height; ++r)
      std::copy_n(&tile.pixels[static_cast<size_t>(r) * tile.width * 3], static_cast<size_t>(tile.width) * 3,
                  &fig.pixels[(static_cast<size_t>(r0 + r) * fig.width + c0) * 3]);
  }
  return fig;
}

std::vector<double> smooth_ema(const std::vector<double>& y, double alpha) {
  CL_CHECK(alpha > 0 && alpha <= 1, "smooth_ema: alpha ", alpha, " outside (0, 1]");
  std::vector<double> out(y.size(), kNaN);
  double mean = 0, weight = 0;
  for (size_t i = 0; i < y.size(); ++i) {
    if (!std::isfinite(y[i])) continue;
    mean = (1 - alpha) * mean + alpha * y[i];
    weight = (1 - alpha) * weight + alpha;
    out[i] = mean / weight;
  }
  return out;
}

std::vector<double> running_mean(const std::vector<double>& y, int window) {
  CL_CHECK(window >= 1, "running_mean: window ", window, " < 1");
  std::vector<double> out(y.size(), kNaN), kept;
  kept.reserve(y.size());
  double sum = 0;
  for (size_t i = 0; i < y.size(); ++i) {
    if (!std::isfinite(y[i])) continue;
    kept.push_back(y[i]);
    sum += y[i];
    if (kept.size() > static_cast<size_t>(window)) sum -= kept[kept.size() - 1 - static_cast<size_t>(window)];
    // Re-add exactly now and then, so rounding does not drift over long logs.
    if (kept.size() % 4096 == 0) {
      sum = 0;
      for (size_t k = kept.size() - std::min(kept.size(), static_cast<size_t>(window)); k < kept.size(); ++k)
        sum += kept[k];
    }
    out[i] = sum / static_cast<double>(std::min(kept.size(), static_cast<size_t>(window)));
  }
  return out;
}

}  // namespace caslayout::eval
