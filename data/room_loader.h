#pragma once
// THE entry point for reading rooms. load_rooms() accepts
//  - an ATISS/DiffuScene tree (folder of room folders + split CSV + dataset_stats.txt),
//  - a single ATISS room folder (boxes.npz [+ room_mask.png]),
//  - a canonical room file (.json document, single room, or .jsonl),
//  - a directory of canonical room files,
//  - a raw 3D-FRONT house JSON or a folder of them (needs the model tables),
// detects which, and returns validated Rooms in the frame of data/layout.h.
// Bad rooms of trees and houses are skipped and reported (strict: fatal);
// canonical files are validated whole and fail with "N errors, first 20 shown".
#include <string>
#include <vector>

#include "data/atiss_io.h"
#include "data/data_config.h"
#include "data/layout.h"

namespace caslayout::data {

struct LoadOptions {
  std::string room_type;            // "" = detect (split CSV name, file header, scene type)
  std::string split;                // "" = all; "train", "val", "test" or "train+val"
  bool strict = false;              // first bad room is fatal instead of skipped
  bool verify_masks = false;        // ATISS: compare room_mask.png with the rasterised floor
  std::string filter;               // "" or "atiss" (docs/design/data.md §5.2)
  const DataConfig* config = nullptr;  // nullptr: built-in config of the room type
  std::string models_csv;           // raw 3D-FRONT: 3D-FUTURE Models.csv
  std::string categories_csv;       // raw 3D-FRONT: ModelCategoryMapping.csv
  bool progress = false;            // progress lines on stderr
};

struct SkippedRoom {
  std::string source;  // path (and room) that was skipped
  std::string reason;
};

struct LoadReport {
  std::string format;                  // "atiss-tree", "atiss-room", "caslayout-json", "caslayout-dir", "3dfront"
  std::string room_type;               // resolved room type ("" if mixed)
  size_t candidates = 0;               // rooms found before skipping / filtering
  std::vector<SkippedRoom> skipped;    // rooms with errors
  std::vector<SkippedRoom> filtered;   // rooms removed by the filter or the split selection (reasons)
  std::vector<std::string> warnings;
  std::vector<std::pair<std::string, double>> mask_agreement;  // uid -> agreement, with verify_masks
  std::vector<RoomFacts> facts;        // parallel to the returned rooms
};

std::vector<Room> load_rooms(const std::string& path, const LoadOptions& opt = {}, LoadReport* report = nullptr);

// The detected format of path ("atiss-tree", ...); throws InputError when none fits.
std::string detect_room_format(const std::string& path);

}  // namespace caslayout::data
