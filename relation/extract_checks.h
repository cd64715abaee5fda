#pragma once
// Data checks that must hold before relation labels can be trusted (docs/design/relations.md
// §1.4): if the front axis had the wrong sign, "front" and "behind" (and left and
// right) would silently swap in every extracted graph.
#include <vector>

#include "data/layout.h"

namespace caslayout::relation {

struct FrameChecks {
  // Dining chairs whose centre is within 1.5 m (box distance) of a dining table,
  // and how many of them have the table's centre in their front half-plane.
  long chair_table_pairs = 0;
  long chairs_facing_table = 0;
  // Nightstands within 1 m of a bed, on the bed's left (+x) or right side.
  long nightstands_left = 0;
  long nightstands_right = 0;

  double facing_rate() const {
    return chair_table_pairs ? double(chairs_facing_table) / double(chair_table_pairs) : 1.0;
  }
  double left_share() const {
    const long n = nightstands_left + nightstands_right;
    return n ? double(nightstands_left) / double(n) : 0.5;
  }
  void add(const FrameChecks& o);
};

FrameChecks frame_checks(const data::Room& room);

}  // namespace caslayout::relation
