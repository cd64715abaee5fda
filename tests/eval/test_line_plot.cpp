#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "eval/line_plot.h"

using namespace caslayout;
using namespace caslayout::eval;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const Rgb kMagenta = {200, 0, 200};
const Rgb kRed = {214, 39, 40};

Rgb pixel(const data::Image& img, int r, int c) { return {img.at(r, c, 0), img.at(r, c, 1), img.at(r, c, 2)}; }

// The pixel where (x, y) lands.
Rgb at_data(const data::Image& img, const PanelAxes& ax, double x, double y) {
  return pixel(img, static_cast<int>(std::lround(ax.row(y))), static_cast<int>(std::lround(ax.col(x))));
}

Series line(std::vector<double> x, std::vector<double> y, Rgb color, std::string name = "") {
  Series s;
  s.x = std::move(x), s.y = std::move(y), s.color = color, s.name = std::move(name);
  return s;
}

long count_color(const data::Image& img, const Rgb& c) {
  long n = 0;
  for (int r = 0; r < img.height; ++r)
    for (int k = 0; k < img.width; ++k) n += pixel(img, r, k) == c;
  return n;
}

}  // namespace

TEST_CASE("nice ticks are multiples of 1, 2 or 5 x 10^k inside the range", "[eval][plot]") {
  CHECK(nice_ticks(0, 1) == std::vector<double>{0, 0.2, 0.4, 0.6, 0.8, 1});
  CHECK(nice_ticks(0, 47000) == std::vector<double>{0, 10000, 20000, 30000, 40000});
  CHECK(nice_ticks(1, 40000) == std::vector<double>{10000, 20000, 30000, 40000});
  CHECK(nice_ticks(0.13, 0.87) == std::vector<double>{0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8});
  CHECK(nice_ticks(-3, 7) == std::vector<double>{-2, 0, 2, 4, 6});
  CHECK(nice_ticks(1.2e-4, 3.4e-4) == std::vector<double>{1.5e-4, 2e-4, 2.5e-4, 3e-4});
  CHECK(nice_ticks(0, 30, 3) == std::vector<double>{0, 10, 20, 30});
  CHECK(nice_step(0.7) == 0.1);
  CHECK(nice_step(2.4) == 0.5);
  CHECK(nice_step(1200) == 200);
}

TEST_CASE("log ticks: decades, 1-2-5 on short ranges, linear when even those are too few", "[eval][plot]") {
  CHECK(log_ticks(1e-4, 2) == std::vector<double>{1e-4, 1e-3, 0.01, 0.1, 1});
  CHECK(log_ticks(1e-8, 10) == std::vector<double>{1e-8, 1e-6, 1e-4, 0.01, 1});  // every 2nd decade
  CHECK(log_ticks(0.05, 1.2) == std::vector<double>{0.05, 0.1, 0.2, 0.5, 1});
  CHECK(log_ticks(0.3, 0.6) == std::vector<double>{0.3, 0.4, 0.5, 0.6});
}

TEST_CASE("tick labels are compact", "[eval][plot]") {
  CHECK(format_tick(0) == "0");
  CHECK(format_tick(1e-17, 0.1) == "0");  // rounding noise of a zero tick
  CHECK(format_tick(1000) == "1k");
  CHECK(format_tick(1000, 200) == "1k");
  CHECK(format_tick(2500, 500) == "2.5k");
  CHECK(format_tick(40000, 10000) == "40k");
  CHECK(format_tick(1200) == "1.2k");
  CHECK(format_tick(1.5e6) == "1.5M");
  CHECK(format_tick(0.00012) == "1.2e-4");
  CHECK(format_tick(1.5e-4, 5e-5) == "1.5e-4");
  CHECK(format_tick(2e-4, 5e-5) == "2e-4");
  CHECK(format_tick(-2e-5) == "-2e-5");
  CHECK(format_tick(1e-4) == "1e-4");
  CHECK(format_tick(1e20) == "1e20");
  CHECK(format_tick(0.25, 0.05) == "0.25");
  CHECK(format_tick(0.1 * 3, 0.1) == "0.3");
  CHECK(format_tick(-0.5, 0.5) == "-0.5");
  CHECK(format_tick(5, 1) == "5");
  CHECK(format_tick(123.456) == "123");
  CHECK(format_tick(0.012345) == "0.0123");
  CHECK(format_tick(0.41) == "0.41");
  CHECK(format_tick(kNaN) == "nan");
}

TEST_CASE("a series' points land on their pixels, in the panel and in the figure", "[eval][plot]") {
  Panel p;
  p.title = "loss", p.x_label = "step", p.y_label = "loss";
  p.series.push_back(line({0, 10}, {0, 10}, kMagenta, "train"));
  const PanelAxes ax = panel_axes(p);
  REQUIRE_FALSE(ax.empty);
  CHECK(ax.x_lo < 0);  // a small margin around the data
  CHECK(ax.x_hi > 10);
  CHECK(ax.y_lo < 0);
  CHECK(ax.y_hi > 10);
  CHECK(ax.left > 0);
  CHECK(ax.right <= 480);
  CHECK(ax.col(ax.x_lo) == Approx(ax.left));
  CHECK(ax.row(ax.y_lo) == Approx(ax.bottom - 1));
  CHECK(ax.row(ax.y_hi) == Approx(ax.top));
  const data::Image img = render_panel(p);
  REQUIRE(img.width == 480);
  REQUIRE(img.height == 300);
  for (double v : {2.5, 5.0, 7.5}) CHECK(at_data(img, ax, v, v) == kMagenta);
  CHECK(at_data(img, ax, 2.5, 7.5) != kMagenta);  // off the line
  CHECK(at_data(img, ax, 7.5, 2.5) != kMagenta);

  // In a figure of two panels the second one sits at its origin.
  Panel q = p;
  q.series[0] = line({0, 10}, {10, 0}, kRed, "val");
  const data::Image fig = render_figure({p, q}, "run", PlotStyle{});
  const auto o0 = figure_panel_origin(0, "run"), o1 = figure_panel_origin(1, "run");
  CHECK(o1[0] == o0[0]);
  CHECK(o1[1] > o0[1] + 480 - 1);
  CHECK(fig.width >= o1[1] + 480);
  const PanelAxes aq = panel_axes(q);
  const int r = static_cast<int>(std::lround(aq.row(7.5))), c = static_cast<int>(std::lround(aq.col(2.5)));
  CHECK(pixel(fig, o1[0] + r, o1[1] + c) == kRed);
  CHECK(pixel(fig, o0[0] + r, o0[1] + c) != kRed);
}

TEST_CASE("a reference line is drawn at its row and widens the range", "[eval][plot]") {
  Panel p;
  p.series.push_back(line({0, 10}, {0, 1}, kMagenta));
  p.refs.push_back({"real 2", 2.0, kRed});
  const PanelAxes ax = panel_axes(p);
  CHECK(ax.y_hi > 2);
  const data::Image img = render_panel(p);
  const int r = static_cast<int>(std::lround(ax.row(2.0)));
  CHECK(pixel(img, r, ax.left + 1) == kRed);  // the first dash
  CHECK(pixel(img, r, ax.left + 3) == kRed);
  CHECK(pixel(img, r + 8, ax.left + 1) != kRed);
  // Without the reference the row is empty.
  Panel bare = p;
  bare.refs.clear();
  const data::Image plain = render_panel(bare);
  CHECK(count_color(plain, kRed) == 0);
}

TEST_CASE("non-finite points are skipped and break the line", "[eval][plot]") {
  Panel p;
  p.series.push_back(line({0, 1, 2, 3, 4}, {0, kNaN, 2, 3, 4}, kMagenta));
  p.series.push_back(line({0, 1, 2}, {kNaN, 1.5, std::numeric_limits<double>::infinity()}, kRed));
  const PanelAxes ax = panel_axes(p);
  REQUIRE_FALSE(ax.empty);
  CHECK(ax.y_lo < 0);
  CHECK(ax.y_lo > -1);
  CHECK(ax.y_hi > 4);
  CHECK(ax.y_hi < 5);  // the infinity did not enter the range
  const data::Image img = render_panel(p);
  CHECK(at_data(img, ax, 3.5, 3.5) == kMagenta);  // between two finite points
  CHECK(at_data(img, ax, 1, 1) != kMagenta);      // (0,0)-(2,2) is not joined across the NaN
  CHECK(at_data(img, ax, 0.5, 0.5) != kMagenta);
  CHECK(at_data(img, ax, 1, 1.5) == kRed);        // a lone finite point still shows, as a dot

  // log y with a zero falls back to linear; with positive data it is used.
  Panel lg;
  lg.log_y = true;
  lg.series.push_back(line({0, 1, 2}, {0.01, 0.1, 1}, kMagenta));
  PanelAxes la = panel_axes(lg);
  CHECK(la.log_y);
  CHECK(la.row(0.1) == Approx((la.row(0.01) + la.row(1)) / 2));  // equal distances per decade
  CHECK(la.y_ticks == std::vector<double>{0.01, 0.1, 1});  // three decades: one tick each
  CHECK(at_data(render_panel(lg), la, 1, 0.1) == kMagenta);
  lg.series[0].y[0] = 0;
  CHECK_FALSE(panel_axes(lg).log_y);
}

TEST_CASE("a panel without finite points says no data", "[eval][plot]") {
  const Rgb kNoData = {150, 150, 150};
  Panel empty;
  empty.title = "sample: r_out";
  CHECK(panel_axes(empty).empty);
  const data::Image img = render_panel(empty);
  CHECK(count_color(img, kNoData) > 50);  // the words "no data"
  Panel nan;
  nan.series.push_back(line({0, 1}, {kNaN, kNaN}, kMagenta, "sampled"));
  CHECK(panel_axes(nan).empty);
  const data::Image img2 = render_panel(nan);
  CHECK(count_color(img2, kNoData) > 50);
  CHECK(count_color(img2, kMagenta) == 0);
  Panel full;
  full.series.push_back(line({0, 1}, {1, 2}, kMagenta, "sampled"));
  CHECK(count_color(render_panel(full), kNoData) == 0);
}

TEST_CASE("a single point and a flat series get a range around them", "[eval][plot]") {
  Panel p;
  p.series.push_back(line({500}, {0.25}, kMagenta));
  const PanelAxes ax = panel_axes(p);
  CHECK(ax.x_lo < 500);
  CHECK(ax.x_hi > 500);
  CHECK(ax.y_lo < 0.25);
  CHECK(ax.y_hi > 0.25);
  CHECK(at_data(render_panel(p), ax, 500, 0.25) == kMagenta);
  // Two training steps: fractional x ticks unless the axis is integral.
  Panel steps;
  steps.series.push_back(line({1, 2}, {2.5, 2.0}, kMagenta));
  CHECK(panel_axes(steps).x_ticks.size() > 2);
  steps.integer_x = true;
  CHECK(panel_axes(steps).x_ticks == std::vector<double>{1, 2});
  CHECK(panel_axes(steps).x_labels == std::vector<std::string>{"1", "2"});
  Panel flat;
  flat.series.push_back(line({0, 1, 2}, {0, 0, 0}, kMagenta));
  const PanelAxes af = panel_axes(flat);
  CHECK(af.y_lo < 0);
  CHECK(af.y_hi > 0);
  CHECK_FALSE(af.y_ticks.empty());
}

TEST_CASE("out-of-range points of a faint series are clipped, not drawn outside the plot", "[eval][plot]") {
  Panel p;
  p.series.push_back(line({0, 10}, {0, 1}, kMagenta));
  Series spike = line({0, 5, 10}, {0.5, 1e12, 0.5}, kRed);
  spike.in_range = false;
  p.series.push_back(spike);
  const PanelAxes ax = panel_axes(p);
  CHECK(ax.y_hi < 2);
  const data::Image img = render_panel(p);
  long outside = 0;
  for (int r = 0; r < img.height; ++r)
    for (int c = 0; c < img.width; ++c)
      if (pixel(img, r, c) == kRed && (r < ax.top || r >= ax.bottom || c < ax.left || c >= ax.right)) ++outside;
  CHECK(outside == 0);
  CHECK(count_color(img, kRed) > 0);
}

TEST_CASE("smoothing: running mean and debiased EMA skip non-finite values", "[eval][plot]") {
  auto rm = running_mean({1, 2, 3, 4}, 2);
  REQUIRE(rm.size() == 4);
  CHECK(rm[0] == 1);
  CHECK(rm[1] == 1.5);
  CHECK(rm[2] == 2.5);
  CHECK(rm[3] == 3.5);
  auto rn = running_mean({1, kNaN, 3}, 2);
  CHECK(rn[0] == 1);
  CHECK(std::isnan(rn[1]));
  CHECK(rn[2] == 2);
  CHECK(running_mean({4, 8}, 1) == std::vector<double>{4, 8});
  auto e = smooth_ema({2, 4}, 0.5);
  CHECK(e[0] == 2);                    // debiased: the first value itself
  CHECK(e[1] == Approx(2.5 / 0.75));  // (0.5 * 1 + 0.5 * 4) / (1 - 0.5^2)
  CHECK(smooth_ema({3, 5}, 1.0) == std::vector<double>{3, 5});
  // A long series: the running mean of a constant stays exact.
  std::vector<double> c(10000, 0.1);
  auto rc = running_mean(c, 333);
  CHECK(rc.back() == Approx(0.1).epsilon(1e-12));
}
