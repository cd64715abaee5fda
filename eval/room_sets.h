#pragma once
// Room sets for evaluation named on the command line as PATH[:SPLITS]: any
// input data::load_rooms reads (ATISS tree, room folder, canonical JSON file or
// folder), optionally restricted to splits joined by '+' ("test", "train+test").
// Rooms come back sorted by uid, so every metric that depends on order (SCA's
// halves, KID's subsets) sees the same order whatever the file order was.
#include <string>
#include <vector>

#include "data/layout.h"
#include "data/room_loader.h"

namespace caslayout::eval {

struct RoomSetSpec {
  std::string path;
  std::vector<std::string> splits;  // empty = all rooms
  std::string text() const;         // back to PATH[:SPLITS]
};

// "DIR:train+test" -> {DIR, {train, test}}. A suffix after the last ':' is a
// split list only if every part is train, val or test; otherwise the whole text
// is the path. `flag` names the option in errors.
RoomSetSpec parse_room_set(const std::string& text, const std::string& flag);

struct RoomSet {
  RoomSetSpec spec;
  std::string room_type;  // resolved ("" if the rooms carry none and none was asked)
  std::vector<data::Room> rooms;
  long skipped = 0;  // rooms the loader skipped as invalid
};

// Loads with `base` (room type, model tables for raw 3D-FRONT, progress; its
// split is ignored) and filters by the spec's splits. Throws InputError when
// nothing is left, naming the spec and the splits that were found instead.
RoomSet load_room_set(const RoomSetSpec& spec, const data::LoadOptions& base, const std::string& flag);

}  // namespace caslayout::eval
