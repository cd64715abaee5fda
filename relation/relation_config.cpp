#include "relation/relation_config.h"

#include <algorithm>
#include <fstream>
#include <set>

#include "relation/relations_json.h"

namespace caslayout::relation {

using detail::JsonObject;
using nlohmann::json;

const char* zone_role_name(ZoneRole r) {
  switch (r) {
    case ZoneRole::Primary:
      return "primary";
    case ZoneRole::Lighting:
      return "lighting";
    case ZoneRole::Others:
      return "others";
  }
  return "?";
}

namespace {

constexpr const char* kFormat = "caslayout-relations-config";
constexpr int kVersion = 1;

void require_positive(JsonObject& o, const std::string& key, double v) {
  if (!(v > 0)) o.fail(key, "expected a positive number, found " + std::to_string(v));
}

void read_thresholds(JsonObject& o, const char* key, double* attach, double* adjacent) {
  if (!o.has(key)) {
    o.touch(key);
    return;
  }
  JsonObject d = o.object(key);
  d.get("attach_m", attach);
  d.get("adjacent_m", adjacent);
  require_positive(d, "attach_m", *attach);
  if (!(*adjacent > *attach))
    d.fail("adjacent_m", "expected adjacent_m > attach_m (" + std::to_string(*attach) +
                             "), found " + std::to_string(*adjacent));
  d.finish();
}

std::vector<ZoneSpec> read_zones(JsonObject& zones, const std::vector<std::string>& classes) {
  const json& arr = zones.required("lists");
  const std::string ptr = zones.pointer("lists");
  if (!arr.is_array() || arr.empty())
    detail::fail_at(zones.source(), ptr, "expected a non-empty array of zone lists");
  std::set<std::string> vocab(classes.begin(), classes.end());
  std::set<std::string> names, covered;
  std::vector<ZoneSpec> out;
  for (size_t i = 0; i < arr.size(); ++i) {
    JsonObject z(arr[i], zones.source(), detail::json_pointer_child(ptr, i));
    ZoneSpec spec;
    spec.name = z.get_string("name");
    if (!names.insert(spec.name).second)
      z.fail("name", "duplicate zone name \"" + spec.name + "\"");
    std::string role = z.get_string("role");
    if (role == "primary")
      spec.role = ZoneRole::Primary;
    else if (role == "lighting")
      spec.role = ZoneRole::Lighting;
    else if (role == "others")
      spec.role = ZoneRole::Others;
    else
      z.fail("role", "expected \"primary\", \"lighting\" or \"others\", found \"" + role + "\"");
    spec.classes = z.get_strings("classes");
    std::set<std::string> mine;
    for (size_t k = 0; k < spec.classes.size(); ++k) {
      const auto& c = spec.classes[k];
      if (!vocab.count(c))
        detail::fail_at(z.source(), detail::json_pointer_child(z.pointer("classes"), k),
                        "\"" + c + "\" is not in this config's classes");
      if (!mine.insert(c).second)
        detail::fail_at(z.source(), detail::json_pointer_child(z.pointer("classes"), k),
                        "\"" + c + "\" listed twice");
      covered.insert(c);
    }
    if (z.has("anchors")) {
      spec.anchors = z.get_strings("anchors");
      if (spec.role != ZoneRole::Primary && !spec.anchors.empty())
        z.fail("anchors", "only primary zones have anchors");
      for (size_t k = 0; k < spec.anchors.size(); ++k)
        if (!mine.count(spec.anchors[k]))
          detail::fail_at(z.source(), detail::json_pointer_child(z.pointer("anchors"), k),
                          "anchor \"" + spec.anchors[k] + "\" is not one of this zone's classes");
    } else {
      z.touch("anchors");
    }
    z.finish();
    out.push_back(std::move(spec));
  }
  for (const auto& c : classes)
    if (!covered.count(c))
      detail::fail_at(zones.source(), ptr,
                      "class \"" + c + "\" is in no zone list (put it in an \"others\" list)");
  return out;
}

}  // namespace

RelationConfig parse_relation_config(const std::string& text, const std::string& source) {
  json root = detail::parse_json_text(text, source);
  JsonObject o(root, source, "");
  RelationConfig cfg;
  cfg.source = source;
  std::string format = o.get_string("format");
  if (format != kFormat)
    o.fail("format", std::string("expected \"") + kFormat + "\", found \"" + format + "\"");
  const json& version = o.required("version");
  if (!version.is_number_integer() || version.get<long long>() != kVersion)
    o.fail("version",
           "expected " + std::to_string(kVersion) + ", found " + detail::json_brief(version));
  cfg.room_type = o.get_string("room_type");

  if (o.has("direction")) {
    JsonObject d = o.object("direction");
    d.get("ray_angle_deg", &cfg.direction.ray_angle_deg);
    d.get("symmetric_containment", &cfg.direction.symmetric_containment);
    if (!(cfg.direction.ray_angle_deg > 0 && cfg.direction.ray_angle_deg <= 45))
      d.fail("ray_angle_deg", "expected an angle in (0, 45] degrees, found " +
                                  std::to_string(cfg.direction.ray_angle_deg));
    d.finish();
  } else {
    o.touch("direction");
  }
  read_thresholds(o, "distance", &cfg.distance.attach_m, &cfg.distance.adjacent_m);
  read_thresholds(o, "arch_distance", &cfg.arch_distance.attach_m, &cfg.arch_distance.adjacent_m);
  if (o.has("align")) {
    JsonObject a = o.object("align");
    a.get("center_tol_m", &cfg.align.center_tol_m);
    a.get("edge_tol_m", &cfg.align.edge_tol_m);
    a.get("yaw_tol_deg", &cfg.align.yaw_tol_deg);
    require_positive(a, "center_tol_m", cfg.align.center_tol_m);
    require_positive(a, "edge_tol_m", cfg.align.edge_tol_m);
    if (!(cfg.align.yaw_tol_deg > 0 && cfg.align.yaw_tol_deg < 45))
      a.fail("yaw_tol_deg", "expected an angle in (0, 45) degrees");
    a.finish();
  } else {
    o.touch("align");
  }
  if (o.has("symmetry")) {
    JsonObject s = o.object("symmetry");
    s.get("size_tol_m", &cfg.symmetry.size_tol_m);
    s.get("zbot_tol_m", &cfg.symmetry.zbot_tol_m);
    s.get("min_sep_m", &cfg.symmetry.min_sep_m);
    s.get("mirror_tol_deg", &cfg.symmetry.mirror_tol_deg);
    std::string same_id = cfg.symmetry.same_jid ? "jid" : "none";
    s.get("same_id", &same_id);
    if (same_id == "jid")
      cfg.symmetry.same_jid = true;
    else if (same_id == "none")
      cfg.symmetry.same_jid = false;
    else
      s.fail("same_id", "expected \"jid\" or \"none\", found \"" + same_id + "\"");
    require_positive(s, "size_tol_m", cfg.symmetry.size_tol_m);
    require_positive(s, "zbot_tol_m", cfg.symmetry.zbot_tol_m);
    if (!(cfg.symmetry.min_sep_m >= 0)) s.fail("min_sep_m", "expected a number >= 0");
    if (!(cfg.symmetry.mirror_tol_deg > 0 && cfg.symmetry.mirror_tol_deg < 90))
      s.fail("mirror_tol_deg", "expected an angle in (0, 90) degrees");
    s.finish();
  } else {
    o.touch("symmetry");
  }
  if (o.has("edges")) {
    JsonObject e = o.object("edges");
    std::string rule = "anchor_then_area";
    e.get("direction_rule", &rule);
    if (rule == "anchor_then_area")
      cfg.edges.direction_rule = DirectionRule::AnchorThenArea;
    else if (rule == "both")
      cfg.edges.direction_rule = DirectionRule::Both;
    else
      e.fail("direction_rule", "expected \"anchor_then_area\" or \"both\", found \"" + rule + "\"");
    e.get("lamp_alignment_only", &cfg.edges.lamp_alignment_only);
    e.finish();
  } else {
    o.touch("edges");
  }
  if (o.has("frame")) {
    JsonObject f = o.object("frame");
    f.get("swap_left_right", &cfg.frame.swap_left_right);
    f.finish();
  } else {
    o.touch("frame");
  }

  cfg.classes = o.get_strings("classes");
  {
    std::set<std::string> seen;
    for (size_t k = 0; k < cfg.classes.size(); ++k)
      if (!seen.insert(cfg.classes[k]).second)
        detail::fail_at(source, detail::json_pointer_child("/classes", k),
                        "class \"" + cfg.classes[k] + "\" listed twice");
    if (cfg.classes.empty()) o.fail("classes", "expected at least one class");
  }
  JsonObject z = o.object("zones");
  z.get("anchor_link_m", &cfg.zones.anchor_link_m);
  require_positive(z, "anchor_link_m", cfg.zones.anchor_link_m);
  cfg.zone_lists = read_zones(z, cfg.classes);
  z.finish();
  o.touch("comment");  // free text documenting the file
  o.finish();
  return cfg;
}

RelationConfig load_relation_config(const std::string& path) {
  return parse_relation_config(detail::read_text_file(path), path);
}

std::string find_relation_config(const std::string& room_type, const std::string& explicit_path,
                                 const std::vector<std::string>& search_dirs) {
  if (!explicit_path.empty()) return explicit_path;
  std::string looked;
  for (const auto& dir : search_dirs) {
    std::string p = dir + "/configs/relations/" + room_type + ".json";
    if (std::ifstream(p).good()) return p;
    looked += "\n  " + p;
  }
  throw InputError("no relation config for room type \"" + room_type +
                   "\"; pass --config FILE (looked in:" + looked + ")");
}

RelationConfig resolve_relation_config(const std::string& room_type, const std::string& explicit_path,
                                       const std::vector<std::string>& search_dirs) {
  return load_relation_config(find_relation_config(room_type, explicit_path, search_dirs));
}

std::string relation_config_to_json(const RelationConfig& cfg, int indent) {
  json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["room_type"] = cfg.room_type;
  j["direction"] = {{"ray_angle_deg", cfg.direction.ray_angle_deg},
                    {"symmetric_containment", cfg.direction.symmetric_containment}};
  j["distance"] = {{"attach_m", cfg.distance.attach_m}, {"adjacent_m", cfg.distance.adjacent_m}};
  j["arch_distance"] = {{"attach_m", cfg.arch_distance.attach_m},
                        {"adjacent_m", cfg.arch_distance.adjacent_m}};
  j["align"] = {{"center_tol_m", cfg.align.center_tol_m},
                {"edge_tol_m", cfg.align.edge_tol_m},
                {"yaw_tol_deg", cfg.align.yaw_tol_deg}};
  j["symmetry"] = {{"size_tol_m", cfg.symmetry.size_tol_m},
                   {"zbot_tol_m", cfg.symmetry.zbot_tol_m},
                   {"min_sep_m", cfg.symmetry.min_sep_m},
                   {"mirror_tol_deg", cfg.symmetry.mirror_tol_deg},
                   {"same_id", cfg.symmetry.same_jid ? "jid" : "none"}};
  j["edges"] = {{"direction_rule",
                 cfg.edges.direction_rule == DirectionRule::Both ? "both" : "anchor_then_area"},
                {"lamp_alignment_only", cfg.edges.lamp_alignment_only}};
  j["frame"] = {{"swap_left_right", cfg.frame.swap_left_right}};
  j["classes"] = cfg.classes;
  json lists = json::array();
  for (const auto& z : cfg.zone_lists) {
    json e = {{"name", z.name}, {"role", zone_role_name(z.role)}, {"classes", z.classes}};
    if (z.role == ZoneRole::Primary) e["anchors"] = z.anchors;
    lists.push_back(e);
  }
  j["zones"] = {{"anchor_link_m", cfg.zones.anchor_link_m}, {"lists", lists}};
  return j.dump(indent);
}

}  // namespace caslayout::relation
