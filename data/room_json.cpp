#include "data/room_json.h"

#include <algorithm>
#include <set>
#include <sstream>

#include "core/error.h"
#include "data/file_util.h"
#include "data/json_cursor.h"
#include "data/polygon.h"
#include "data/validate.h"
#include "data/vocab.h"

namespace caslayout::data {

namespace {

using nlohmann::json;

// ATISS order: translation [x, y_up, z] = [cx, cz, cy]; half_size [sx, sy_up, sz] = [hx, hz, hy].
json obb_translation(const Obb& b) { return json::array({b.cx, b.cz, b.cy}); }
json obb_half_size(const Obb& b) { return json::array({b.hx, b.hz, b.hy}); }

void read_obb(const JsonCursor& c, Obb* b) {
  auto t = c.at("translation").as_doubles(3);
  auto s = c.at("half_size").as_doubles(3);
  b->cx = t[0], b->cz = t[1], b->cy = t[2];
  b->hx = s[0], b->hz = s[1], b->hy = s[2];
  b->theta = c.at("angle").as_double();
}

ElementKind parse_kind(const JsonCursor& c) {
  std::string k = c.as_string();
  if (k == "wall") return ElementKind::Wall;
  if (k == "door") return ElementKind::Door;
  if (k == "window") return ElementKind::Window;
  c.fail("expected \"wall\", \"door\" or \"window\", found \"" + k + "\"");
}

// Splits text into lines, remembering 1-based line numbers of non-blank lines.
std::vector<std::pair<int, std::string>> nonblank_lines(const std::string& text) {
  std::vector<std::pair<int, std::string>> out;
  std::istringstream is(text);
  int n = 0;
  for (std::string line; std::getline(is, line);) {
    ++n;
    if (line.find_first_not_of(" \t\r") != std::string::npos) out.push_back({n, line});
  }
  return out;
}

}  // namespace

json room_to_json(const Room& r) {
  json j = json::object();
  j["uid"] = r.uid;
  j["room_type"] = r.room_type;
  if (!r.scene_type.empty()) j["scene_type"] = r.scene_type;
  j["split"] = r.split;
  j["ceiling"] = r.ceiling;
  json poly = json::array();
  for (const auto& v : r.floor_polygon) poly.push_back(json::array({v[0], v[1]}));
  j["floor_polygon_xz"] = poly;
  json objs = json::array();
  for (const auto& o : r.objects) {
    json oj = json::object();
    oj["label"] = o.label;
    if (!o.jid.empty()) oj["jid"] = o.jid;
    oj["translation"] = obb_translation(o.obb);
    oj["half_size"] = obb_half_size(o.obb);
    oj["angle"] = o.obb.theta;
    objs.push_back(oj);
  }
  j["objects"] = objs;
  json els = json::array();
  for (const auto& e : r.elements) {
    json ej = json::object();
    ej["type"] = element_kind_name(e.kind);
    ej["translation"] = obb_translation(e.obb);
    ej["half_size"] = obb_half_size(e.obb);
    ej["angle"] = e.obb.theta;
    els.push_back(ej);
  }
  j["elements"] = els;
  return j;
}

Room room_from_json(const JsonCursor& c, const std::string& room_type_default) {
  c.reject_unknown_keys({"format", "version", "uid", "room_type", "scene_type", "split", "ceiling",
                         "floor_polygon_xz", "objects", "elements"});
  Room r;
  r.uid = c.at("uid").as_string();
  r.room_type = c.has("room_type") ? c.at("room_type").as_string() : room_type_default;
  if (r.room_type.empty()) c.fail("missing \"room_type\" (in the room or the document)");
  r.scene_type = c.get_string("scene_type", "");
  r.split = c.get_string("split", "");
  r.ceiling = c.get_double("ceiling", 2.8);
  JsonCursor poly = c.at("floor_polygon_xz");
  for (size_t i = 0; i < poly.size(); ++i) {
    auto v = poly.at(i).as_doubles(2);
    r.floor_polygon.push_back({v[0], v[1]});
  }
  // Store counter-clockwise (in ground X, Y) whatever the file's winding.
  if (signed_area(r.floor_polygon) < 0) std::reverse(r.floor_polygon.begin(), r.floor_polygon.end());
  JsonCursor objs = c.at("objects");
  for (size_t i = 0; i < objs.size(); ++i) {
    JsonCursor o = objs.at(i);
    o.reject_unknown_keys({"label", "jid", "translation", "half_size", "angle"});
    Object ob;
    ob.label = o.at("label").as_string();
    ob.jid = o.get_string("jid", "");
    read_obb(o, &ob.obb);
    r.objects.push_back(std::move(ob));
  }
  if (c.has("elements")) {
    JsonCursor els = c.at("elements");
    for (size_t i = 0; i < els.size(); ++i) {
      JsonCursor e = els.at(i);
      e.reject_unknown_keys({"type", "translation", "half_size", "angle"});
      Element el;
      el.kind = parse_kind(e.at("type"));
      read_obb(e, &el.obb);
      r.elements.push_back(el);
    }
  } else if (polygon_problem(r.floor_polygon).empty()) {
    // No explicit elements: walls follow the floor outline (docs/design/data.md §9).
    r.elements = walls_from_polygon(merge_collinear(r.floor_polygon), r.ceiling);
  }
  return r;
}

std::string rooms_to_document(const std::vector<Room>& rooms, const std::string& room_type) {
  std::string out = "{\"format\": \"caslayout-rooms\", \"version\": " + std::to_string(kRoomJsonVersion) +
                    ", \"room_type\": " + json(room_type).dump() + ", \"units\": \"m\", \"up\": \"y\",\n \"rooms\": [";
  for (size_t i = 0; i < rooms.size(); ++i) out += (i ? ",\n  " : "\n  ") + room_to_json(rooms[i]).dump();
  out += rooms.empty() ? "]}\n" : "\n ]}\n";
  return out;
}

std::string rooms_to_jsonl(const std::vector<Room>& rooms) {
  std::string out;
  for (const auto& r : rooms) {
    json j = json::object();
    j["format"] = "caslayout-room";
    j["version"] = kRoomJsonVersion;
    json body = room_to_json(r);
    for (auto& [k, v] : body.items()) j[k] = v;
    out += j.dump() + "\n";
  }
  return out;
}

namespace {

void check_header(const JsonCursor& c, const char* expected_format) {
  std::string f = c.at("format").as_string();
  if (f != expected_format)
    c.at("format").fail(std::string("expected \"") + expected_format + "\", found \"" + f + "\"");
  int64_t v = c.at("version").as_int();
  if (v != kRoomJsonVersion)
    c.at("version").fail(detail::cat("room format version ", v, ", this build reads version ", kRoomJsonVersion));
}

struct ErrorList {
  std::vector<std::string> items;
  size_t count = 0;
  void add(const std::string& s) {
    ++count;
    if (items.size() < 20) items.push_back(s);
  }
};

void validate_into(const Room& r, const std::string& file, int line, const std::string& prefix, const Vocab* vocab,
                   ErrorList* errs) {
  ValidateOptions vo;
  vo.vocab = vocab;
  for (const auto& is : validate_room(r, vo)) {
    if (is.warning) continue;
    errs->add(SourceLoc{file, line, 0, prefix + is.field}.str() + ": " + is.message);
  }
}

}  // namespace

std::vector<Room> read_rooms_file(const std::string& path, const Vocab* vocab) {
  return parse_rooms_text(read_text_file(path), path, vocab);
}

std::vector<Room> parse_rooms_text(const std::string& text, const std::string& path, const Vocab* vocab) {
  std::vector<Room> rooms;
  ErrorList errs;
  std::set<std::string> uids;
  auto note_uid = [&](const Room& r, const std::string& where) {
    if (!uids.insert(r.uid).second) errs.add(where + ": duplicate room uid \"" + r.uid + "\" in this file");
  };
  size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) throw InputError(SourceLoc{path, 0, 0, ""}, "empty file (expected room JSON)");
  // JSON Lines: several top-level objects, one per line. A single document may
  // span many lines, so try the whole text first.
  bool whole_ok = true;
  JsonCursor doc = [&]() {
    try {
      return JsonCursor::parse(text, path);
    } catch (const InputError&) {
      whole_ok = false;
      return JsonCursor::parse("null", path);
    }
  }();
  if (whole_ok && doc.is_object() && doc.has("format") && doc.at("format").is_string() &&
      doc.at("format").as_string() == "caslayout-rooms") {
    doc.reject_unknown_keys({"format", "version", "room_type", "units", "up", "rooms"});
    check_header(doc, "caslayout-rooms");
    if (doc.has("units") && doc.at("units").as_string() != "m") doc.at("units").fail("expected \"m\"");
    if (doc.has("up") && doc.at("up").as_string() != "y") doc.at("up").fail("expected \"y\"");
    std::string rt = doc.get_string("room_type", "");
    JsonCursor list = doc.at("rooms");
    for (size_t i = 0; i < list.size(); ++i) {
      std::string prefix = "/rooms/" + std::to_string(i);
      try {
        Room r = room_from_json(list.at(i), rt);
        validate_into(r, path, 0, prefix, vocab, &errs);
        note_uid(r, SourceLoc{path, 0, 0, prefix + "/uid"}.str());
        rooms.push_back(std::move(r));
      } catch (const InputError& e) {
        errs.add(e.what());
      }
    }
  } else if (whole_ok && doc.is_object()) {
    check_header(doc, "caslayout-room");
    Room r = room_from_json(doc, "");
    validate_into(r, path, 0, "", vocab, &errs);
    rooms.push_back(std::move(r));
  } else {
    // JSON Lines (or a malformed single document: report its parse error).
    auto lines = nonblank_lines(text);
    if (lines.size() <= 1 || text[first] != '{') JsonCursor::parse(text, path);  // throws the parse error
    for (const auto& [ln, line] : lines) {
      try {
        JsonCursor c = JsonCursor::parse(line, path, ln);
        check_header(c, "caslayout-room");
        Room r = room_from_json(c, "");
        validate_into(r, path, ln, "", vocab, &errs);
        note_uid(r, SourceLoc{path, ln, 0, "/uid"}.str());
        rooms.push_back(std::move(r));
      } catch (const InputError& e) {
        errs.add(e.what());
      }
    }
  }
  if (errs.count > 0) {
    std::string msg = detail::cat(errs.count, errs.count == 1 ? " error" : " errors",
                                  errs.count > errs.items.size() ? ", first 20 shown" : "", ":");
    for (const auto& e : errs.items) msg += "\n  " + e;
    throw InputError(SourceLoc{path, 0, 0, ""}, msg);
  }
  return rooms;
}

}  // namespace caslayout::data
