#pragma once
// A floor plan written by hand: a polygon with optional doors and windows
// (docs/inference.md "Polygon floor plans"):
//   {"format": "caslayout-floor-plan", "uid": "studio", "room_type": "bedroom", "ceiling": 2.8,
//    "polygon": [[-2, -1.5], [2, -1.5], [2, 1.5], [-2, 1.5]],
//    "doors":   [{"from": [-0.5, 1.5], "to": [0.4, 1.5], "bottom": 0, "top": 2.1}],
//    "windows": [{"from": [2, -0.8], "to": [2, 0.8], "bottom": 0.9, "top": 2.1}]}
// Ground coordinates (X, Y) in metres, either orientation (made counter-clockwise);
// walls come from the polygon's edges. An opening is a segment along a wall; its
// normal is turned to point into the room. Also the entry point for every --room
// argument of `caslayout sample`: polygon files, canonical room JSON, ATISS folders
// and trees.
#include <string>
#include <vector>

#include "data/layout.h"

namespace caslayout::infer {

// True when the file is a floor-plan JSON (has "polygon" or the format name).
bool is_floor_plan_file(const std::string& path);
// Throws InputError naming the file and the JSON pointer: fewer than 3 points, a
// self-intersecting or degenerate polygon, an opening of zero length or not on the
// floor plan's boundary (farther than 0.25 m), bottom >= top, unknown keys.
data::Room read_floor_plan(const std::string& path, const std::string& room_type_default);

struct RoomInputOptions {
  std::string room_type;  // the models' room type
  std::string split;      // "" = all; trees only
  int limit = 0;          // 0 = all rooms
};
// Any --room argument: a floor-plan file, or whatever data::load_rooms reads.
std::vector<data::Room> read_room_input(const std::string& path, const RoomInputOptions& opt);
// The rooms of a sampling run: read_room_input(path), or with no path the one room
// of --no-floor-plan (uid "no_floor_plan", the models' room type, nothing in it).
std::vector<data::Room> read_task_rooms(const std::string& path, const RoomInputOptions& opt);

}  // namespace caslayout::infer
