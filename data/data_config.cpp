#include "data/data_config.h"

#include <map>
#include <mutex>
#include <sstream>

#include "core/error.h"
#include "data/embedded_configs.h"
#include "data/file_util.h"
#include "data/json_cursor.h"

namespace caslayout::data {

namespace {

// Resolves "a/b/../c" textually (embedded keys are plain relative paths).
std::string normalize_rel(const std::string& p) {
  std::vector<std::string> parts;
  std::stringstream ss(p);
  for (std::string s; std::getline(ss, s, '/');) {
    if (s.empty() || s == ".") continue;
    if (s == ".." && !parts.empty() && parts.back() != "..") parts.pop_back();
    else parts.push_back(s);
  }
  std::string out;
  for (const auto& s : parts) out += (out.empty() ? "" : "/") + s;
  return out;
}

// Reads a referenced file either from disk (dir given) or from the embedded set.
struct Resolver {
  std::string dir;        // directory of the config on disk, or "" for embedded
  std::string embed_dir;  // "data" for embedded configs
  std::string read(const std::string& rel, std::string* shown) const {
    if (!dir.empty() || rel.empty() || rel[0] == '/') {
      std::string path = (rel[0] == '/') ? rel : join_path(dir, rel);
      *shown = path;
      return read_text_file(path);
    }
    std::string key = normalize_rel(embed_dir + "/" + rel);
    *shown = "configs/" + key;
    const auto& files = embedded_config_files();
    auto it = files.find(key);
    if (it == files.end()) throw InputError(SourceLoc{*shown, 0, 0, ""}, "no such built-in config file");
    return it->second;
  }
};

std::set<std::string> read_id_list(const std::string& text) {
  std::set<std::string> ids;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty() && line[0] != '#') ids.insert(line);
  }
  return ids;
}

DataConfig parse_data_config(const JsonCursor& c, const Resolver& res) {
  c.reject_unknown_keys({"format", "version", "room_type", "vocab", "mask", "max_furniture", "max_elements",
                         "max_elements_percentile", "default_ceiling", "wall_merge_turn_deg", "unmapped_objects",
                         "atiss_filter", "augment", "note"});
  if (c.at("format").as_string() != "caslayout-data-config")
    c.at("format").fail("expected \"caslayout-data-config\"");
  if (c.at("version").as_int() != 1)
    c.at("version").fail(detail::cat("this build reads data config version 1, found ", c.at("version").as_int()));
  DataConfig d;
  d.source = c.file();
  d.room_type = canonical_room_type(c.at("room_type").as_string());
  std::string vshown;
  std::string vtext = res.read(c.at("vocab").as_string(), &vshown);
  d.vocab = parse_vocab(JsonCursor::parse(vtext, vshown));
  if (canonical_room_type(d.vocab.room_type) != d.room_type)
    c.at("vocab").fail("the vocabulary is for \"" + d.vocab.room_type + "\", the config for \"" + d.room_type + "\"");
  JsonCursor m = c.at("mask");
  m.reject_unknown_keys({"extent", "size", "render_size"});
  d.mask_extent = m.at("extent").as_double();
  d.mask_size = static_cast<int>(m.at("size").as_int());
  d.render_size = static_cast<int>(m.at("render_size").as_int());
  if (d.mask_extent <= 0) m.at("extent").fail("expected a positive extent in metres");
  if (d.mask_size < 4 || d.mask_size > 1024) m.at("size").fail("expected a mask size in [4, 1024]");
  if (d.render_size < 4 || d.render_size > 4096) m.at("render_size").fail("expected a size in [4, 4096]");
  d.max_furniture = static_cast<int>(c.at("max_furniture").as_int());
  if (d.max_furniture < 1 || d.max_furniture > 1000) c.at("max_furniture").fail("expected 1..1000");
  d.max_elements = static_cast<int>(c.at("max_elements").as_int());
  if (d.max_elements < 0 || d.max_elements > 1000) c.at("max_elements").fail("expected 0 (derive) or 1..1000");
  d.max_elements_percentile = c.get_double("max_elements_percentile", 99.5);
  d.default_ceiling = c.get_double("default_ceiling", 2.8);
  if (d.default_ceiling <= 0) c.at("default_ceiling").fail("expected a positive height");
  d.wall_merge_turn_deg = c.get_double("wall_merge_turn_deg", 1.0);
  std::string pol = c.get_string("unmapped_objects", "drop_object");
  if (pol == "drop_object") d.unmapped = UnmappedPolicy::DropObject;
  else if (pol == "reject_room") d.unmapped = UnmappedPolicy::RejectRoom;
  else c.at("unmapped_objects").fail("expected \"drop_object\" or \"reject_room\", found \"" + pol + "\"");

  JsonCursor f = c.at("atiss_filter");
  f.reject_unknown_keys({"room_type_contains", "min_boxes", "max_boxes", "max_floor_extent", "require_any_of",
                         "min_box_bottom", "max_box_top", "min_scale", "max_scale", "invalid_rooms", "black_list"});
  AtissFilterConfig& af = d.filter;
  af.room_type_contains = f.at("room_type_contains").as_string();
  af.min_boxes = static_cast<int>(f.at("min_boxes").as_int());
  af.max_boxes = static_cast<int>(f.at("max_boxes").as_int());
  af.max_floor_extent = f.at("max_floor_extent").as_double();
  af.require_any_of = f.at("require_any_of").as_strings();
  for (size_t i = 0; i < af.require_any_of.size(); ++i)
    if (d.vocab.class_index(af.require_any_of[i]) < 0)
      f.at("require_any_of").at(i).fail("\"" + af.require_any_of[i] + "\" is not a class of the vocabulary");
  af.min_box_bottom = f.at("min_box_bottom").as_double();
  af.max_box_top = f.at("max_box_top").as_double();
  af.min_scale = f.at("min_scale").as_double();
  af.max_scale = f.at("max_scale").as_double();
  std::string shown;
  if (f.has("invalid_rooms")) af.invalid_rooms = read_id_list(res.read(f.at("invalid_rooms").as_string(), &shown));
  if (f.has("black_list")) af.black_list = read_id_list(res.read(f.at("black_list").as_string(), &shown));

  JsonCursor a = c.at("augment");
  a.reject_unknown_keys({"rotate_90", "permute_slots", "p_mask_elements", "p_no_floor_plan", "p_completion"});
  d.augment.rotate_90 = a.at("rotate_90").as_bool();
  d.augment.permute_slots = a.at("permute_slots").as_bool();
  auto prob = [&](const char* k) {
    double p = a.at(k).as_double();
    if (p < 0 || p > 1) a.at(k).fail(detail::cat("expected a probability in [0, 1], found ", p));
    return p;
  };
  d.augment.p_mask_elements = prob("p_mask_elements");
  d.augment.p_no_floor_plan = prob("p_no_floor_plan");
  d.augment.p_completion = prob("p_completion");
  return d;
}

}  // namespace

DataConfig load_data_config(const std::string& path) {
  std::string dir = path.find('/') == std::string::npos ? "." : path.substr(0, path.find_last_of('/'));
  return parse_data_config(JsonCursor::parse_file(path), Resolver{dir, ""});
}

const DataConfig& builtin_data_config(const std::string& room_type) {
  static std::mutex mu;
  static std::map<std::string, DataConfig> cache;
  std::string rt = canonical_room_type(room_type);
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(rt);
  if (it != cache.end()) return it->second;
  const auto& files = embedded_config_files();
  auto f = files.find("data/" + rt + ".json");
  CL_CHECK(f != files.end(), "configs/data/", rt, ".json was not embedded at build time");
  DataConfig d = parse_data_config(JsonCursor::parse(f->second, "configs/data/" + rt + ".json"), Resolver{"", "data"});
  d.source = "configs/data/" + rt + ".json (built in)";
  return cache.emplace(rt, std::move(d)).first->second;
}

}  // namespace caslayout::data
