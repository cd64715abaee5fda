#pragma once
// Line plots of our own on data::Image, for learning curves (`caslayout train
// curves`): a figure is a grid of panels; a panel has a title, axis labels, any
// number of named line series and optional horizontal reference lines (e.g. the
// "real" value of a metric measured on real rooms), with a legend. Axes get
// "nice" ticks (1, 2 or 5 x 10^k), compact tick labels (1k, 0.25, 1.2e-4), an
// optional log-scale y and an automatic range with a small margin. Non-finite
// points are skipped: a line breaks there. Text is the 5x7 font of
// data/bitmap_font.h at font_scale (2 = 14 px capitals, legible at 100 % zoom).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "data/image_io.h"

namespace caslayout::eval {

using Rgb = std::array<uint8_t, 3>;

// A categorical palette (blue, orange, green, red, purple, ...); wraps around.
Rgb palette_color(int i);
// c mixed with white: amount 0 = c, 1 = white (a faint version of a colour).
Rgb lighten(const Rgb& c, double amount);

struct Series {
  std::string name;              // legend entry; "" = not in the legend
  std::vector<double> x, y;      // same length; non-finite points are skipped
  Rgb color = {31, 119, 180};
  int thickness = 2;             // line width in pixels
  bool markers = false;          // a square dot at every point (sparse series)
  bool in_range = true;          // false: not used for the auto range (e.g. a faint raw
                                 // series behind its smoothed version), clipped to the plot
};

struct RefLine {
  std::string label;             // drawn above the line's right end, e.g. "real 0.25"
  double y = 0;
  Rgb color = {214, 39, 40};
};

struct Panel {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  std::vector<RefLine> refs;     // dashed horizontal lines across the plot
  bool log_y = false;            // used only when every finite y (and ref) is > 0, else linear
  bool integer_x = false;        // x ticks on whole numbers only (training steps)
};

struct PlotStyle {
  int panel_width = 480, panel_height = 300;
  int font_scale = 2;            // titles, tick labels, axis labels, legend
  int columns = 3;               // panels per row of a figure
  int gap = 8;                   // pixels between panels and around the figure
};

// Where a panel's data lands, in the panel's own pixel coordinates.
struct PanelAxes {
  int left = 0, top = 0, right = 0, bottom = 0;  // plot area: columns [left, right), rows [top, bottom)
  double x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;  // data range shown (y in data units, also for log)
  bool log_y = false;                            // log scale in effect
  bool empty = true;                             // no finite point in any series: "no data"
  std::vector<double> x_ticks, y_ticks;
  std::vector<std::string> x_labels, y_labels;
  // Data -> fractional pixel column / row; pixel (std::lround(row(y)), std::lround(col(x))).
  double col(double x) const;
  double row(double y) const;
};

// Tick spacing 1, 2 or 5 x 10^k closest to span / target.
double nice_step(double span, int target = 5);
// Multiples of nice_step(hi - lo, target) within [lo, hi] (ends included up to
// rounding). Requires lo < hi.
std::vector<double> nice_ticks(double lo, double hi, int target = 5);
// Ticks of a log axis, 0 < lo < hi: powers of ten (every k-th decade when there
// are many); with fewer than three decades also 2x and 5x; when even those give
// fewer than two ticks, nice_ticks(lo, hi).
std::vector<double> log_ticks(double lo, double hi);
// Compact label: "0", "0.25", "-3", "1k", "2.5k", "40k", "1.5M", "1.2e-4" (|v| < 0.01
// and |v| >= 1e15 in e-notation). step > 0 (the tick spacing) sets the decimals so
// neighbouring labels differ; step = 0 keeps three significant digits.
std::string format_tick(double v, double step = 0);

// The axes render_panel uses for p (computed from the data alone).
PanelAxes panel_axes(const Panel& p, const PlotStyle& style = {});
// One panel, style.panel_width x style.panel_height, RGB on white.
data::Image render_panel(const Panel& p, const PlotStyle& style = {});
// Panels on a grid of style.columns, with `title` (may be "") across the top.
// Panel i sits at figure_panel_origin(i, ...) (row, col).
data::Image render_figure(const std::vector<Panel>& panels, const std::string& title, const PlotStyle& style = {});
std::array<int, 2> figure_panel_origin(size_t i, const std::string& title, const PlotStyle& style = {});

// Smoothing for noisy train losses. Non-finite inputs stay non-finite in the output
// and do not enter the average.
// Exponential moving average with weight alpha in (0, 1] on the newest value,
// debiased at the start (the first output is the first value).
std::vector<double> smooth_ema(const std::vector<double>& y, double alpha);
// Mean of the last `window` finite values up to and including each point (window >= 1).
std::vector<double> running_mean(const std::vector<double>& y, int window);

}  // namespace caslayout::eval
