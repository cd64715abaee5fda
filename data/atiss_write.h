#pragma once
// Writer of the ATISS / DiffuScene preprocessed format (docs/design/data.md §2), the
// inverse of data/atiss_io.h: one room as boxes.npz + room_mask.png, and the
// tree files around a set of rooms (dataset_stats.txt, a split CSV), so that
// ATISS/DiffuScene tools and our own `data import` read generated rooms.
//
// boxes.npz (np.savez_compressed layout by default) holds every key of docs/design/data.md §2.2:
// uids, jids, scene_id, scene_uid, scene_type, json_path, room_layout,
// floor_plan_vertices / faces / centroid, class_labels, translations, sizes,
// angles. The floor mesh is the triangulated floor polygon at height 0 with
// centroid (0, 0, 0), so reading it back gives the same polygon exactly (up to
// merging collinear corners). Doors and windows, which ATISS has no key for,
// go to extra keys (caslayout_element_types / _translations / _sizes /
// _angles) that ATISS tools ignore; so does caslayout_ceiling.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "data/layout.h"

namespace caslayout::data {

struct Vocab;

struct AtissWriteOptions {
  const Vocab* vocab = nullptr;           // nullptr: built-in for the room's type
  std::vector<std::string> class_labels;  // one-hot columns; empty: vocab classes + "start", "end"
  int mask_size = 0;                      // room_mask.png side; 0: the data config's render_size (256)
  double mask_extent = 0;                 // metres; 0: the data config's (3.1 bedroom, 6.2 living/dining)
  std::string scene_id;                   // room instance id (the split CSV's key); "": the room uid
  bool compress = true;                   // np.savez_compressed (deflate) like ATISS; false: np.savez (stored)
};

struct AtissRoomFiles {
  std::vector<uint8_t> boxes_npz;
  std::vector<uint8_t> room_mask_png;
};

// Throws InputError naming the room uid (and object) when the room cannot be
// written: no valid floor polygon, a label outside the class labels, a
// non-finite number.
AtissRoomFiles atiss_room_files(const Room& room, const AtissWriteOptions& opt = {});

// dataset_stats.txt (docs/design/data.md §4) over `rooms` (all of one type): bounds of
// translations, sizes and angles, class_labels, object_types, class
// frequencies, class order and furniture counts.
std::string atiss_dataset_stats(const std::vector<Room>& rooms, const AtissWriteOptions& opt = {});

}  // namespace caslayout::data
