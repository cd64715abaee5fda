#pragma once
// ATISS's filter_function (docs/design/data.md §5.2) as data: which rules a room breaks.
#include <string>
#include <vector>

#include "data/atiss_io.h"
#include "data/data_config.h"

namespace caslayout::data {

// Reason codes of every failed rule (empty = the room passes), named as in the
// shared set's room_manifest.csv: "unmapped_object", "no_bed",
// "floor_larger_than_limit", "fewer_than_3_boxes", "more_than_13_boxes",
// "black_listed_jid", "instance_scale_outside_1e-5..5", "box_below_floor",
// "box_top_above_4m", "invalid_room", "room_type_mismatch". Facts that are
// unknown (-1 / empty) fall back to what the Room itself shows.
std::vector<std::string> atiss_filter_reasons(const Room& room, const RoomFacts& facts, const DataConfig& cfg);

}  // namespace caslayout::data
