#pragma once
// Reader of the ATISS / DiffuScene preprocessed format (docs/design/data.md §2): one room
// folder (boxes.npz + room_mask.png) and the tree around it (split CSV,
// dataset_stats.txt, and the optional room_manifest.csv of the shared set).
#include <map>
#include <string>
#include <vector>

#include "data/layout.h"
#include "data/raster.h"

namespace caslayout::data {

struct Vocab;
struct NpzFile;

// What a reader knows about a room beyond the Room itself; the ATISS filter
// needs it. -1 / empty = unknown.
struct RoomFacts {
  std::string room_id;               // room instance id, e.g. "MasterBedroom-28057"
  int n_source_objects = -1;         // objects before unmapped ones were dropped
  int n_unmapped = -1;               // objects without a class in the vocabulary
  std::vector<std::string> source_jids;  // jids of every source object (incl. dropped)
  double min_scale = 0, max_scale = 0;   // instance scale range, valid when scale_known
  bool scale_known = false;
  bool scale_out_of_range = false;   // recorded by the source (manifest) when scales are not
  bool scale_flag_known = false;
};

struct AtissRoomOptions {
  std::string room_type;            // canonical type; required
  const Vocab* vocab = nullptr;     // nullptr: built-in for room_type
  std::vector<std::string> class_labels;  // dataset_stats class_labels (with start/end); empty: vocab + start/end
  double ceiling = 2.8;
  double wall_merge_turn_deg = 1.0;
  bool verify_mask = false;         // read room_mask.png and compare with the rasterised floor
  double mask_extent = 3.1;
  int mask_size = 256;              // expected room_mask.png side (DataConfig::render_size)
};

struct AtissRoomResult {
  Room room;
  RoomFacts facts;
  double mask_agreement = -1;  // fraction of room_mask.png pixels equal to the rasterised floor
  std::vector<std::string> warnings;
};

// Reads dir/boxes.npz (and dir/room_mask.png when verify_mask). Throws
// InputError naming the file and key on any problem.
AtissRoomResult read_atiss_room(const std::string& dir, const AtissRoomOptions& opt);
// The same from an already parsed archive (verify_mask is ignored); `uid_default`
// names the room when the archive has no scene_uid.
AtissRoomResult atiss_room_from_npz(const NpzFile& z, const std::string& uid_default, const AtissRoomOptions& opt);

// The floor outline (merged, counter-clockwise, centred on the floor-plan
// centroid) from floor_plan_vertices / floor_plan_faces; `warning` notes
// extra loops (holes, islands) that were ignored.
Polygon floor_from_mesh(const std::vector<double>& vertices_xyz, const std::vector<int64_t>& faces,
                        const std::array<double, 3>& centroid, double merge_turn_deg, std::string* problem,
                        std::string* warning);

// "<room_id>,<split>" lines. Throws on malformed lines.
std::map<std::string, std::string> read_split_csv(const std::string& path);
// class_labels of dataset_stats.txt.
std::vector<std::string> read_stats_class_labels(const std::string& path);

// The tree's files, found by name: "" when absent.
struct AtissTreeFiles {
  std::string split_csv, stats, manifest, room_type_hint;
  std::vector<std::string> room_dirs;  // sub-folders holding boxes.npz, sorted
};
AtissTreeFiles scan_atiss_tree(const std::string& dir);

}  // namespace caslayout::data
