#pragma once
// Raw 3D-FRONT house JSON (docs/design/data.md §7) -> rooms: floor polygon from the Floor
// meshes, walls from its outline, doors and windows from the Door / Window /
// BayWindow meshes of the whole house snapped onto this room's walls
// (docs/design/relations.md §4.2), and furniture boxes from the 3D-FUTURE tables
// (Models.csv bounding boxes, whose units mix metres and centimetres, and
// ModelCategoryMapping.csv categories) mapped to the room type's classes.
#include <array>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "data/atiss_io.h"
#include "data/data_config.h"
#include "data/layout.h"

namespace caslayout::data {

struct LoadOptions;
struct LoadReport;

struct ModelInfo {
  std::array<double, 3> min{}, max{};  // raw-model bounding box as in Models.csv (units as stored)
  std::string category;                // ModelCategoryMapping.csv category ("" = Others)
  bool has_bbox = false, has_category = false;
};

struct ModelTables {
  std::map<std::string, ModelInfo> models;  // jid -> info
  std::string models_csv, categories_csv;
};

ModelTables read_model_tables(const std::string& models_csv, const std::string& categories_csv);

// Which of our room types a 3D-FRONT room type ("MasterBedroom") belongs to:
// "bedroom" if it contains "bed", "livingroom" for "living", "diningroom" for
// "dining"; "" otherwise. With `wanted` set, a LivingDiningRoom counts for both.
std::string front_room_family(const std::string& front_type, const std::string& wanted);

struct FrontRoomResult {
  Room room;
  RoomFacts facts;
  std::vector<std::string> warnings;
  int openings_without_geometry = 0;  // door/window furniture entries with no mesh
};

struct FrontOptions {
  std::string room_type;  // "" = every bed/living/dining room by its family
  const DataConfig* config = nullptr;  // nullptr: built-in per room type
};

// Converts every furnished room of one house. Rooms that cannot be converted
// are returned through `bad` (uid, reason) and left out.
std::vector<FrontRoomResult> read_front_house(const std::string& path, const ModelTables& tables,
                                              const FrontOptions& opt,
                                              std::vector<std::pair<std::string, std::string>>* bad,
                                              std::vector<std::pair<std::string, std::string>>* not_imported);

// load_rooms() backend for a house file or a folder of them.
void load_front_rooms(const std::string& path, const LoadOptions& opt, LoadReport& rep,
                      const std::function<void(Room, RoomFacts, const std::string&, const DataConfig&)>& offer,
                      const std::function<void(const std::string&, const std::string&)>& skip);

// Unit rule for Models.csv boxes (3dfront_raw README): a model is in
// centimetres if its largest extent exceeds 10x the largest value of the
// furniture entry's own size/bbox (when known, > 0), else if it exceeds 20.
double model_unit_scale(const ModelInfo& m, double furniture_size_hint);

// yaw = 2 atan2(q_y, q_w) wrapped to [-pi, pi) (ATISS z_angle, docs/design/data.md §7.2).
double yaw_from_quaternion(double qx, double qy, double qz, double qw, bool* tilted);

}  // namespace caslayout::data
