#pragma once
// Room-level transforms used by batching (docs/design/cascade.md §8): exact 90-degree
// rotations about the room centre, and the explicit reduction of rooms with
// more building elements than m_max (docs/design/cascade.md §2: merge the shortest walls,
// never silently).
#include <cstdint>
#include <vector>

#include "data/layout.h"

namespace caslayout::data {

// Rotates everything (furniture, elements, floor polygon) by k * 90 degrees
// counter-clockwise in the ground plane (X, Y): a point goes to R(k pi/2) p and a
// yaw theta becomes theta - k pi/2 (wrapped to [-pi, pi]), so an object's front
// turns with the room. k is taken mod 4; quarter turns use exact 0/±1 sines.
Room rotate_room(const Room& room, int quarter_turns);

// m_max = the given percentile (e.g. 99.5) of the element counts of `rooms`.
int derive_m_max(const std::vector<Room>& rooms, double percentile);

// Reduces room.elements to at most m_max: repeatedly merges the shortest wall
// with the neighbouring wall it turns least against (one segment spanning
// both); if only doors and windows remain in excess, drops the shortest ones.
// Returns the number of elements removed (0 if the room already fits).
int reduce_elements(Room& room, int m_max);

}  // namespace caslayout::data
