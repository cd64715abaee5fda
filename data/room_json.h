#pragma once
// The canonical room JSON of caslayout (schema "caslayout-rooms" version 1,
// documented in docs/data.md): what `data import` writes and training reads.
// Three forms: a rooms document {"format": "caslayout-rooms", "rooms": [...]},
// a single room {"format": "caslayout-room", ...}, or JSON Lines with one
// single-room object per line. Numbers use the ATISS convention (y up):
// translation [x, y, z], half_size [sx, sy, sz] along local (x, y, z), angle =
// yaw about +y; floor_polygon_xz lists (x, z) corners.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "data/layout.h"

namespace caslayout::data {

class JsonCursor;
struct Vocab;

constexpr int kRoomJsonVersion = 1;

// One room as a JSON object (without the "format"/"version" keys).
nlohmann::json room_to_json(const Room& r);
// Parses one room object. room_type_default applies when the object has none.
// Structural problems throw InputError with the JSON pointer; semantic checks
// are separate (validate_room).
Room room_from_json(const JsonCursor& c, const std::string& room_type_default);

// A rooms document: header, then one room per line.
std::string rooms_to_document(const std::vector<Room>& rooms, const std::string& room_type);
// JSON Lines: one self-describing room per line.
std::string rooms_to_jsonl(const std::vector<Room>& rooms);

// Reads any of the three forms from a file (the form is detected). Every room is
// parsed and validated; all problems are collected, then an InputError reports
// "N errors, first 20 shown". vocab == nullptr uses the built-in vocabulary of
// each room's type.
std::vector<Room> read_rooms_file(const std::string& path, const Vocab* vocab = nullptr);
// The same for text already in memory; `path` names it in messages.
std::vector<Room> parse_rooms_text(const std::string& text, const std::string& path, const Vocab* vocab = nullptr);

}  // namespace caslayout::data
