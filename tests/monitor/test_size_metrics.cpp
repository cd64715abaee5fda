// The property stage's size scores: size_error (nearest train object) is blind to a
// whole class drawn from the big end of its range; size_shift (class medians) sees it.
#include <catch2/catch.hpp>
#include <cmath>

#include "monitor/size_metrics.h"

using namespace caslayout;

namespace {

data::Object object(const std::string& label, double hx, double hy, double hz) {
  data::Object o;
  o.label = label;
  o.obb.hx = hx;
  o.obb.hy = hy;
  o.obb.hz = hz;
  return o;
}

data::Room room(std::vector<data::Object> objects) {
  data::Room r;
  r.objects = std::move(objects);
  return r;
}

// Train nightstands from 0.2 to 0.4 (median 0.3) on x; beds fixed.
std::vector<data::Room> train_rooms() {
  std::vector<data::Room> rooms;
  for (double x : {0.2, 0.25, 0.3, 0.35, 0.4})
    rooms.push_back(room({object("nightstand", x, 0.25, 0.2), object("double_bed", 1.0, 0.5, 1.1)}));
  return rooms;
}

}  // namespace

TEST_CASE("size metrics: real sizes score 0; a class at the big end shifts, though each size is seen", "[monitor]") {
  const monitor::SizeTable t = monitor::size_table(train_rooms());
  REQUIRE(t.at("nightstand").size() == 5);
  CHECK(monitor::size_error(train_rooms(), t) == Approx(0).margin(1e-12));
  CHECK(monitor::size_shift(train_rooms(), t) == Approx(0).margin(1e-12));

  // Every sampled nightstand is the biggest train one: size_error 0, size_shift ln(0.4/0.3)/3.
  std::vector<data::Room> big;
  for (int k = 0; k < 4; ++k) big.push_back(room({object("nightstand", 0.4, 0.25, 0.2)}));
  CHECK(monitor::size_error(big, t) == Approx(0).margin(1e-12));
  CHECK(monitor::size_shift(big, t) == Approx(std::log(0.4 / 0.3) / 3).epsilon(1e-9));

  // Weighted by object counts: 3 shifted nightstands and 1 exact bed.
  std::vector<data::Room> mixed = {room({object("nightstand", 0.4, 0.25, 0.2), object("nightstand", 0.4, 0.25, 0.2),
                                         object("nightstand", 0.4, 0.25, 0.2), object("double_bed", 1.0, 0.5, 1.1)})};
  CHECK(monitor::size_shift(mixed, t) == Approx(0.75 * std::log(0.4 / 0.3) / 3).epsilon(1e-9));

  // A class the train rooms never show is skipped; nothing scored is NaN.
  CHECK(std::isnan(monitor::size_shift({room({object("throne", 1, 1, 1)})}, t)));
  CHECK(std::isnan(monitor::size_error({room({object("throne", 1, 1, 1)})}, t)));
}
