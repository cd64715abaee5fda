#include "data/vocab.h"

#include <algorithm>
#include <mutex>

#include "core/error.h"
#include "data/embedded_configs.h"
#include "data/json_cursor.h"

namespace caslayout::data {

int Vocab::class_index(const std::string& label) const {
  auto it = std::lower_bound(classes.begin(), classes.end(), label);
  if (it != classes.end() && *it == label) return static_cast<int>(it - classes.begin());
  // Not sorted (a user vocabulary may list classes in any order): linear scan.
  for (size_t i = 0; i < classes.size(); ++i)
    if (classes[i] == label) return static_cast<int>(i);
  return -1;
}

std::string Vocab::node_type_name(int t) const {
  if (t >= 0 && t < num_classes()) return classes[t];
  if (t == element_type(ElementKind::Wall)) return "wall";
  if (t == element_type(ElementKind::Door)) return "door";
  if (t == element_type(ElementKind::Window)) return "window";
  if (t == none_type()) return "none";
  return "?";
}

std::string Vocab::map_category(const std::string& raw) const {
  auto it = category_map.find(normalize_category(raw));
  return it == category_map.end() ? "" : it->second;
}

std::string normalize_category(const std::string& raw) {
  std::string s;
  for (char c : raw) s += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s.compare(i, 3, " / ") == 0) {
      out += '/';
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

const std::vector<std::string>& known_room_types() {
  static const std::vector<std::string> types = {"bedroom", "livingroom", "diningroom"};
  return types;
}

std::string canonical_room_type(const std::string& name) {
  std::string s;
  for (char c : name)
    if (c != '_' && c != '-' && c != ' ') s += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (s == "bed" || s == "bedroom" || s == "bedrooms") return "bedroom";
  if (s == "living" || s == "livingroom" || s == "livingrooms") return "livingroom";
  if (s == "dining" || s == "diningroom" || s == "diningrooms") return "diningroom";
  throw InputError(SourceLoc{"", 0, 0, "room_type"},
                   "unknown room type \"" + name + "\" (expected bedroom, livingroom or diningroom)");
}

Vocab parse_vocab(const JsonCursor& c) {
  c.reject_unknown_keys({"format", "version", "room_type", "note", "classes", "category_map"});
  if (c.at("format").as_string() != "caslayout-vocab")
    c.at("format").fail("expected \"caslayout-vocab\", found \"" + c.at("format").as_string() + "\"");
  if (c.at("version").as_int() != 1)
    c.at("version").fail(detail::cat("this build reads vocabulary version 1, found ", c.at("version").as_int()));
  Vocab v;
  v.source = c.file();
  v.room_type = c.at("room_type").as_string();
  v.classes = c.at("classes").as_strings();
  if (v.classes.empty()) c.at("classes").fail("expected at least one class");
  for (size_t i = 0; i < v.classes.size(); ++i) {
    const std::string& k = v.classes[i];
    if (k.empty() || k == "wall" || k == "door" || k == "window" || k == "none" || k == "start" || k == "end")
      c.at("classes").at(i).fail("\"" + k + "\" is reserved and cannot be a furniture class");
    if (std::count(v.classes.begin(), v.classes.end(), k) > 1) c.at("classes").at(i).fail("duplicate class \"" + k + "\"");
  }
  JsonCursor m = c.at("category_map");
  for (const auto& key : m.keys()) {
    std::string cls = m.at(key).as_string();
    if (v.class_index(cls) < 0) m.at(key).fail("\"" + cls + "\" is not in \"classes\"");
    v.category_map[normalize_category(key)] = cls;
  }
  return v;
}

Vocab load_vocab(const std::string& path) { return parse_vocab(JsonCursor::parse_file(path)); }

const Vocab& builtin_vocab(const std::string& room_type) {
  static std::mutex mu;
  static std::map<std::string, Vocab> cache;
  std::string rt = canonical_room_type(room_type);
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(rt);
  if (it != cache.end()) return it->second;
  const auto& files = embedded_config_files();
  auto f = files.find("vocab/" + rt + ".json");
  CL_CHECK(f != files.end(), "configs/vocab/", rt, ".json was not embedded at build time");
  Vocab v = parse_vocab(JsonCursor::parse(f->second, "configs/vocab/" + rt + ".json"));
  CL_CHECK(v.room_type == rt, "embedded vocabulary room_type mismatch");
  return cache.emplace(rt, std::move(v)).first->second;
}

}  // namespace caslayout::data
