#pragma once
// Semantic checks of a Room (docs/design/data.md §10): labels in the vocabulary, finite
// numbers, positive sizes, |angle| <= pi, a simple floor polygon, valid split,
// slot limits. Used by every reader, so a room that passes can be trusted.
#include <string>
#include <vector>

#include "data/layout.h"

namespace caslayout::data {

struct Vocab;

struct ValidateOptions {
  const Vocab* vocab = nullptr;  // nullptr: the built-in vocabulary of room.room_type
  int max_furniture = 0;         // 0 = no limit
  int max_elements = 0;          // 0 = no limit
  std::string limits_source;     // config file named in limit messages
  double element_wall_tol = 0.05;  // warn when a door/window is farther from every wall line
};

struct RoomIssue {
  std::string field;    // relative JSON-pointer-like path, e.g. "/objects/3/half_size"
  std::string message;  // what was expected, what was found
  bool warning = false; // warnings do not reject the room
};

std::vector<RoomIssue> validate_room(const Room& room, const ValidateOptions& opt = {});
// Only the errors (not warnings), formatted "field: message".
std::vector<std::string> room_errors(const Room& room, const ValidateOptions& opt = {});

}  // namespace caslayout::data
