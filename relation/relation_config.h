#pragma once
// Every tunable of relation extraction (docs/design/relations.md §10) and the zone lists of one
// room type, read from configs/relations/<room_type>.json. Threshold keys may be
// omitted (the docs/design/relations.md default applies); the class vocabulary and the zone
// lists must be given, because they are data, not code. Unknown keys are errors.
#include <string>
#include <vector>

namespace caslayout::relation {

// Which object of a retained pair is the reference B (docs/design/relations.md §5).
enum class DirectionRule {
  AnchorThenArea,  // the anchor if exactly one is an anchor, else the larger footprint
  Both,            // ablation: store both directions
};

enum class ZoneRole {
  Primary,   // lounging, dining, bedding: all relations inside an instance, anchors link instances
  Lighting,  // lamps: alignment (x/y-center) with every other object
  Others,    // no furniture-furniture relations (wall/door/window edges only)
};
const char* zone_role_name(ZoneRole r);

struct ZoneSpec {
  std::string name;
  ZoneRole role = ZoneRole::Primary;
  std::vector<std::string> classes;
  std::vector<std::string> anchors;  // a subset of classes; Primary zones only
};

struct RelationConfig {
  std::string source;  // file it was read from ("" for built-in defaults)
  std::string room_type;

  struct {
    double ray_angle_deg = 30;  // phi: the sector rays lean this far out from the edge normal
    bool symmetric_containment = false;
  } direction;
  struct {
    double attach_m = 0.2;
    double adjacent_m = 1.5;
  } distance, arch_distance;
  struct {
    double center_tol_m = 0.10;
    double edge_tol_m = 0.05;
    double yaw_tol_deg = 5;
  } align;
  struct {
    double size_tol_m = 0.05;  // on full extents
    double zbot_tol_m = 0.05;
    double min_sep_m = 0.1;
    double mirror_tol_deg = 10;
    // Require the same CAD model (jid) when both objects have one; objects without a
    // jid are compared on class and size only.
    bool same_jid = true;
  } symmetry;
  struct {
    DirectionRule direction_rule = DirectionRule::AnchorThenArea;
    bool lamp_alignment_only = true;
  } edges;
  struct {
    double anchor_link_m = 1.5;
  } zones;
  struct {
    bool swap_left_right = false;  // prompt convention (+x = right) for export and import
  } frame;

  std::vector<std::string> classes;  // the room type's vocabulary
  std::vector<ZoneSpec> zone_lists;
};

// Reads and validates a config file. Throws InputError naming the file and the JSON
// pointer of the offending field.
RelationConfig load_relation_config(const std::string& path);
// Same, from text already in memory; `source` names it in errors.
RelationConfig parse_relation_config(const std::string& text, const std::string& source);

// The config file for a room type: `explicit_path` if not empty, else
// <dir>/configs/relations/<room_type>.json for the first of `search_dirs` holding
// one. Throws InputError listing where it looked.
std::string find_relation_config(const std::string& room_type, const std::string& explicit_path,
                                 const std::vector<std::string>& search_dirs);

// find_relation_config, then load_relation_config.
RelationConfig resolve_relation_config(const std::string& room_type,
                                       const std::string& explicit_path,
                                       const std::vector<std::string>& search_dirs);

// The config as JSON text in the file format (all keys written), for echoing the
// settings used into output files.
std::string relation_config_to_json(const RelationConfig& cfg, int indent = 2);

}  // namespace caslayout::relation
