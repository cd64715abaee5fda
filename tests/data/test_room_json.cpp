// Canonical room JSON: exact round trips, the three file forms, and whole-file
// validation with JSON pointers.
#include <catch2/catch.hpp>

#include <functional>

#include "core/error.h"
#include "data/file_util.h"
#include "data/json_cursor.h"
#include "data/room_json.h"
#include "data/room_loader.h"
#include "tests/data/data_test_util.h"
#include "tests/test_util.h"

using namespace caslayout;
using namespace caslayout::data;

namespace {
Room small_room() {
  Room r;
  r.uid = "house_Bedroom-1";
  r.room_type = "bedroom";
  r.split = "train";
  r.ceiling = 2.6;
  r.floor_polygon = {{-2, -1.5}, {2, -1.5}, {2, 1.5}, {-2, 1.5}};
  Object o;
  o.label = "double_bed";
  o.jid = "abc";
  o.obb = {0.1, -0.2, 0.5, 1.0, 1.1, 0.5, 0.3};
  r.objects.push_back(o);
  Element d;
  d.kind = ElementKind::Door;
  d.obb = {2, 0.3, 1.05, 0.45, 0, 1.05, -M_PI / 2};
  r.elements.push_back(d);
  return r;
}

std::string write_tmp(const std::string& name, const std::string& text) {
  std::string dir = test::scratch_dir("room_json");
  std::string p = dir + "/" + name;
  write_file_atomic(p, text);
  return p;
}
}  // namespace

TEST_CASE("canonical JSON -> room -> JSON is byte-identical", "[data][json]") {
  // An imported real tree: ATISS -> canonical doc -> read -> doc.
  std::vector<Room> rooms = load_rooms(test::samples("ssr3dfront/livingroom"));
  REQUIRE(rooms.size() == 50);
  std::string doc1 = rooms_to_document(rooms, "livingroom");
  std::string p = write_tmp("living.json", doc1);
  std::vector<Room> back = read_rooms_file(p);
  CHECK(rooms_to_document(back, "livingroom") == doc1);
  std::string l1 = rooms_to_jsonl(back);
  std::string q = write_tmp("living.jsonl", l1);
  CHECK(rooms_to_jsonl(read_rooms_file(q)) == l1);
  // And the values survive, field by field.
  REQUIRE(back.size() == rooms.size());
  CHECK(back[7].objects.size() == rooms[7].objects.size());
  CHECK(back[7].objects[0].obb.cx == rooms[7].objects[0].obb.cx);
  CHECK(back[7].elements.size() == rooms[7].elements.size());
}

TEST_CASE("a single-room document, clockwise polygons and derived walls", "[data][json]") {
  nlohmann::json j = room_to_json(small_room());
  j["format"] = "caslayout-room";
  j["version"] = 1;
  j.erase("elements");
  // Clockwise in (x, z): the reader stores it counter-clockwise.
  j["floor_polygon_xz"] = {{-2, 1.5}, {2, 1.5}, {2, -1.5}, {-2, -1.5}};
  std::vector<Room> rs = read_rooms_file(write_tmp("one.json", j.dump(2)));
  REQUIRE(rs.size() == 1);
  CHECK(rs[0].floor_polygon[0] == std::array<double, 2>{-2, -1.5});
  REQUIRE(rs[0].elements.size() == 4);  // walls from the outline, one per edge
  for (const auto& w : rs[0].elements) {
    CHECK(w.kind == ElementKind::Wall);
    CHECK(w.obb.hz == Approx(1.3));
    // +y points into the room: a step inward from the wall centre stays inside.
    auto v = w.obb.axis_y();
    CHECK(std::fabs(w.obb.cx + 0.1 * v[0]) < std::fabs(w.obb.cx) + 1e-12);
    CHECK(std::fabs(w.obb.cy + 0.1 * v[1]) <= std::fabs(w.obb.cy) + 1e-12);
  }
}

TEST_CASE("whole-file validation reports every error with its JSON pointer", "[data][json]") {
  nlohmann::json doc = {{"format", "caslayout-rooms"}, {"version", 1}, {"room_type", "bedroom"}, {"rooms", nlohmann::json::array()}};
  for (int i = 0; i < 8; ++i) doc["rooms"].push_back(room_to_json(small_room()));
  for (int i = 0; i < 8; ++i) doc["rooms"][i]["uid"] = "r" + std::to_string(i);
  doc["rooms"][1]["objects"][0]["label"] = "spaceship";
  doc["rooms"][2]["objects"][0]["half_size"] = {0.8, -0.1, 2.0};
  doc["rooms"][3]["floor_polygon_xz"] = {{0, 0}, {1, 0}};
  doc["rooms"][4]["floor_polygon_xz"] = {{0, 0}, {2, 2}, {2, 0}, {0, 1}};  // a bow tie
  doc["rooms"][5]["split"] = "training";
  doc["rooms"][6]["objects"][0]["angle"] = 4.0;
  doc["rooms"][7]["uid"] = "r0";
  std::string msg = error_of([&] { read_rooms_file(write_tmp("bad.json", doc.dump())); });
  CHECK_THAT(msg, Catch::Contains("7 errors"));
  CHECK_THAT(msg, Catch::Contains("/rooms/1/objects/0/label: unknown class \"spaceship\""));
  CHECK_THAT(msg, Catch::Contains("/rooms/2/objects/0/half_size: expected 3 positive half sizes"));
  CHECK_THAT(msg, Catch::Contains("/rooms/3/floor_polygon_xz: a polygon needs at least 3 vertices"));
  CHECK_THAT(msg, Catch::Contains("/rooms/4/floor_polygon_xz: self-intersecting"));
  CHECK_THAT(msg, Catch::Contains("/rooms/5/split"));
  CHECK_THAT(msg, Catch::Contains("/rooms/6/objects/0/angle"));
  CHECK_THAT(msg, Catch::Contains("duplicate room uid \"r0\""));
}

TEST_CASE("structural JSON problems", "[data][json]") {
  SECTION("malformed JSON gives line:col") {
    std::string msg = error_of([&] { read_rooms_file(write_tmp("m.json", "{\"format\": \"caslayout-rooms\",\n  \"rooms\": [,]}")); });
    CHECK_THAT(msg, Catch::Contains("m.json:2:") && Catch::Contains("malformed JSON"));
  }
  SECTION("missing key and wrong type name the pointer") {
    nlohmann::json j = room_to_json(small_room());
    j["format"] = "caslayout-room";
    j["version"] = 1;
    j["objects"][0].erase("translation");
    CHECK_THAT(error_of([&] { read_rooms_file(write_tmp("k.json", j.dump())); }),
               Catch::Contains("/objects/0: missing required key \"translation\""));
    j = room_to_json(small_room());
    j["format"] = "caslayout-room";
    j["version"] = 1;
    j["objects"][0]["translation"] = {1, "x", 2};
    CHECK_THAT(error_of([&] { read_rooms_file(write_tmp("t.json", j.dump())); }),
               Catch::Contains("/objects/0/translation: expected numbers"));
  }
  SECTION("non-finite numbers") {
    std::string text = room_to_json(small_room()).dump();
    text.insert(1, "\"format\": \"caslayout-room\", \"version\": 1, ");
    size_t p = text.find("\"ceiling\":2.6");
    REQUIRE(p != std::string::npos);
    text.replace(p, 13, "\"ceiling\":1e999");
    CHECK_FALSE(error_of([&] { read_rooms_file(write_tmp("n.json", text)); }).empty());
  }
  SECTION("unknown keys and versions") {
    nlohmann::json j = room_to_json(small_room());
    j["format"] = "caslayout-room";
    j["version"] = 2;
    CHECK_THAT(error_of([&] { read_rooms_file(write_tmp("v.json", j.dump())); }), Catch::Contains("version 2"));
    j["version"] = 1;
    j["objects"][0]["lable"] = "x";
    CHECK_THAT(error_of([&] { read_rooms_file(write_tmp("u.json", j.dump())); }), Catch::Contains("did you mean \"label\""));
  }
  SECTION("JSON Lines errors carry the line number") {
    std::string good = rooms_to_jsonl({small_room()});
    std::string bad = good + good.substr(0, good.size() / 2) + "\n";
    CHECK_THAT(error_of([&] { read_rooms_file(write_tmp("l.jsonl", bad)); }), Catch::Contains("l.jsonl:2"));
  }
}
