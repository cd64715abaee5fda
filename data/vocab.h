#pragma once
// Furniture vocabularies per room type (configs/vocab/*.json, docs/design/data.md §3/§5.1)
// and the node-type vocabulary of docs/design/cascade.md §2: V = furniture classes, then
// wall, door, window, then None (25 for bedrooms, 28 for living/dining rooms).
#include <map>
#include <string>
#include <vector>

#include "data/layout.h"

namespace caslayout::data {

class JsonCursor;

struct Vocab {
  std::string room_type;                               // "bedroom", "livingroom", "diningroom"
  std::vector<std::string> classes;                    // furniture classes, sorted (ATISS order)
  std::map<std::string, std::string> category_map;     // normalised 3D-FUTURE category -> class
  std::string source;                                  // file it came from, for messages

  int class_index(const std::string& label) const;     // -1 if not a class
  int num_classes() const { return static_cast<int>(classes.size()); }
  // Node types: [0, C) furniture, C wall, C+1 door, C+2 window, C+3 None.
  int num_node_types() const { return num_classes() + 4; }
  int element_type(ElementKind k) const { return num_classes() + static_cast<int>(k); }
  int none_type() const { return num_classes() + 3; }
  std::string node_type_name(int t) const;
  // The class of a raw 3D-FUTURE category, or "" if the map has none.
  std::string map_category(const std::string& raw_category) const;
};

// "King-size Bed" -> "king-size bed"; "Sideboard / Side Cabinet / Console Table"
// -> "sideboard/side cabinet/console table" (ATISS normalisation).
std::string normalize_category(const std::string& raw);

// "bedroom", "bedrooms", "bed" -> "bedroom"; "living", "livingroom(s)" ->
// "livingroom"; "dining", ... -> "diningroom". Throws InputError otherwise.
std::string canonical_room_type(const std::string& name);
const std::vector<std::string>& known_room_types();

Vocab parse_vocab(const JsonCursor& c);
Vocab load_vocab(const std::string& path);
// The vocabulary compiled in from configs/vocab/<room_type>.json.
const Vocab& builtin_vocab(const std::string& room_type);

}  // namespace caslayout::data
