// The ATISS writer against our own reader: a written room folder reads back
// with the same labels, jids and boxes (to float precision), the same floor
// polygon, and a room_mask.png equal to the rasterised floor; a tree of them
// goes through load_rooms (what `data import` runs) unchanged.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "data/atiss_io.h"
#include "data/atiss_write.h"
#include "data/file_util.h"
#include "data/image_io.h"
#include "data/npz_io.h"
#include "data/polygon.h"
#include "data/raster.h"
#include "data/room_loader.h"
#include "data/triangulate.h"
#include "data/vocab.h"
#include "tests/data/data_test_util.h"

using namespace caslayout;
using namespace caslayout::data;

namespace {

Room l_room() {
  Room r;
  r.uid = "gen_room#3";
  r.room_type = "bedroom";
  r.ceiling = 2.6;
  r.floor_polygon = {{-2.0, -1.5}, {2.0, -1.5}, {2.0, 0.3}, {0.5, 0.3}, {0.5, 1.5}, {-2.0, 1.5}};
  r.elements = walls_from_polygon(r.floor_polygon, r.ceiling);
  Element door = r.elements[0];
  door.kind = ElementKind::Door;
  door.obb.hx = 0.45, door.obb.cz = 1.0, door.obb.hz = 1.0;
  r.elements.push_back(door);
  auto obj = [](const char* label, Obb b, const char* jid) {
    Object o;
    o.label = label;
    o.obb = b;
    o.jid = jid;
    return o;
  };
  r.objects.push_back(obj("double_bed", {-0.9, 0.4, 0.45, 0.95, 1.05, 0.45, 0.0}, "jid-bed"));
  r.objects.push_back(obj("nightstand", {-1.7, -0.9, 0.25, 0.22, 0.2, 0.25, M_PI / 2}, ""));
  r.objects.push_back(obj("wardrobe", {1.6, -0.6, 1.1, 0.5, 0.3, 1.1, -0.7123456789}, "jid-w"));
  return r;
}

float f(double v) { return static_cast<float>(v); }

void write_room_dir(const std::string& dir, const Room& r, const AtissWriteOptions& opt = {}) {
  AtissRoomFiles files = atiss_room_files(r, opt);
  std::filesystem::create_directories(dir);
  write_file_atomic(join_path(dir, "boxes.npz"), files.boxes_npz);
  write_file_atomic(join_path(dir, "room_mask.png"), files.room_mask_png);
}

void check_same_objects(const Room& a, const Room& b) {
  REQUIRE(a.objects.size() == b.objects.size());
  for (size_t i = 0; i < a.objects.size(); ++i) {
    const Object &x = a.objects[i], &y = b.objects[i];
    INFO("object " << i);
    CHECK(x.label == y.label);
    CHECK(x.jid == y.jid);
    CHECK(f(x.obb.cx) == f(y.obb.cx));
    CHECK(f(x.obb.cy) == f(y.obb.cy));
    CHECK(f(x.obb.cz) == f(y.obb.cz));
    CHECK(f(x.obb.hx) == f(y.obb.hx));
    CHECK(f(x.obb.hy) == f(y.obb.hy));
    CHECK(f(x.obb.hz) == f(y.obb.hz));
    CHECK(f(x.obb.theta) == f(y.obb.theta));
  }
}

// Same corners in the same cyclic order (the reader's outline may start elsewhere).
bool same_cycle(const Polygon& a, const Polygon& b) {
  if (a.size() != b.size() || a.empty()) return false;
  for (size_t shift = 0; shift < a.size(); ++shift) {
    bool all = true;
    for (size_t i = 0; i < a.size() && all; ++i) all = a[(i + shift) % a.size()] == b[i];
    if (all) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("triangulate_polygon covers simple polygons exactly", "[data][atiss_write]") {
  Polygon l = {{-2.0, -1.5}, {2.0, -1.5}, {2.0, 0.3}, {0.5, 0.3}, {0.5, 1.5}, {-2.0, 1.5}};
  Polygon collinear = {{0, 0}, {1, 0}, {2, 0}, {2, 1}, {0, 1}};
  Polygon comb = {{0, 0}, {5, 0}, {5, 2}, {4, 2}, {4, 1}, {3, 1}, {3, 2}, {2, 2}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  for (Polygon p : {l, collinear, comb}) {
    for (bool reversed : {false, true}) {
      if (reversed) std::reverse(p.begin(), p.end());
      auto tris = triangulate_polygon(p);
      double area = 0;
      for (const auto& t : tris) {
        double a = signed_area({p[t[0]], p[t[1]], p[t[2]]});
        CHECK(a > 0);  // counter-clockwise, non-degenerate
        area += a;
      }
      CHECK(area == Approx(std::fabs(signed_area(p))).epsilon(1e-12));
      CHECK(tris.size() <= p.size() - 2);
    }
  }
  CHECK(triangulate_polygon({{0, 0}, {1, 0}}).empty());
}

TEST_CASE("an ATISS room folder reads back as the room that was written", "[data][atiss_write]") {
  std::string dir = test::scratch_dir("atiss_write_one") + "/room";
  Room r = l_room();
  write_room_dir(dir, r);
  AtissRoomOptions ao;
  ao.room_type = "bedroom";
  ao.ceiling = r.ceiling;
  ao.verify_mask = true;
  AtissRoomResult back = read_atiss_room(dir, ao);
  CHECK(back.room.uid == r.uid);
  CHECK(back.facts.room_id == r.uid);
  CHECK(back.warnings.empty());
  check_same_objects(r, back.room);
  // The floor comes back from the triangle mesh exactly (doubles), up to where the outline starts.
  CHECK(same_cycle(back.room.floor_polygon, r.floor_polygon));
  CHECK(back.mask_agreement == 1.0);

  // Every docs/design/data.md key is present with its dtype and shape; doors go to the extension keys.
  NpzFile z = read_npz(dir + "/boxes.npz");
  for (const char* k : {"uids", "jids", "scene_id", "scene_uid", "scene_type", "json_path", "room_layout",
                        "floor_plan_vertices", "floor_plan_faces", "floor_plan_centroid", "class_labels",
                        "translations", "sizes", "angles"})
    CHECK(z.has(k));
  CHECK(z.get("class_labels").descr == "<f4");
  CHECK(z.get("class_labels").shape == std::vector<int64_t>{3, 23});
  CHECK(z.get("angles").shape == std::vector<int64_t>{3, 1});
  CHECK(z.get("room_layout").shape == std::vector<int64_t>{256, 256, 1});
  CHECK(z.get("floor_plan_faces").descr == "<i8");
  CHECK(z.get("floor_plan_vertices").descr == "<f8");
  CHECK(z.get("scene_type").to_strings() == std::vector<std::string>{"bedroom"});
  CHECK(z.get("caslayout_element_types").to_strings() == std::vector<std::string>{"door"});
  Image mask = read_mask_png(dir + "/room_mask.png");
  CHECK(mask.channels == 1);
  CHECK(mask.pixels == rasterize_floor(r.floor_polygon, 256, 3.1).pixels);
  CHECK(z.get("room_layout").data == mask.pixels);
}

TEST_CASE("real sample rooms survive write -> read unchanged", "[data][atiss_write]") {
  for (const char* type : {"bedroom", "livingroom"}) {
    AtissTreeFiles t = scan_atiss_tree(test::samples(std::string("ssr3dfront/") + type));
    REQUIRE(t.room_dirs.size() >= 5);
    for (size_t i = 0; i < 5; ++i) {
      AtissRoomOptions ao;
      ao.room_type = type;
      Room r = read_atiss_room(t.room_dirs[i], ao).room;
      std::string dir = test::scratch_dir(std::string("atiss_write_real_") + type) + "/r";
      write_room_dir(dir, r);
      ao.verify_mask = true;
      ao.mask_extent = builtin_data_config(type).mask_extent;
      AtissRoomResult back = read_atiss_room(dir, ao);
      INFO(r.uid);
      check_same_objects(r, back.room);
      CHECK(same_cycle(back.room.floor_polygon, r.floor_polygon));
      CHECK(back.mask_agreement == 1.0);
    }
  }
}

TEST_CASE("a written tree goes through load_rooms (data import) unchanged", "[data][atiss_write]") {
  std::string tree = test::scratch_dir("atiss_write_tree");
  Room a = l_room(), b = l_room();
  b.uid = "gen_room#4";
  b.objects.pop_back();
  std::vector<Room> rooms = {a, b};
  std::string csv;
  for (size_t i = 0; i < rooms.size(); ++i) {
    AtissWriteOptions wo;
    wo.scene_id = "s" + std::to_string(i);
    write_room_dir(tree + "/" + wo.scene_id, rooms[i], wo);
    csv += wo.scene_id + ",test\n";
  }
  write_file_atomic(tree + "/bedroom_threed_front_splits.csv", csv);
  write_file_atomic(tree + "/dataset_stats.txt", atiss_dataset_stats(rooms));
  auto stats = nlohmann::json::parse(read_text_file(tree + "/dataset_stats.txt"));
  CHECK(stats.at("class_labels").size() == 23);
  CHECK(stats.at("bounds_sizes").at(3).get<double>() == Approx(0.95));
  LoadOptions lo;
  lo.verify_masks = true;
  LoadReport rep;
  std::vector<Room> back = load_rooms(tree, lo, &rep);
  CHECK(rep.format == "atiss-tree");
  CHECK(rep.room_type == "bedroom");
  CHECK(rep.skipped.empty());
  REQUIRE(back.size() == 2);
  std::sort(back.begin(), back.end(), [](const Room& x, const Room& y) { return x.uid < y.uid; });
  for (size_t i = 0; i < 2; ++i) {
    CHECK(back[i].uid == rooms[i].uid);
    CHECK(back[i].split == "test");
    check_same_objects(rooms[i], back[i]);
  }
}

TEST_CASE("the ATISS writer refuses rooms it cannot represent", "[data][atiss_write]") {
  Room r = l_room();
  Room no_floor = r;
  no_floor.floor_polygon.clear();
  CHECK_THROWS_AS(atiss_room_files(no_floor), InputError);
  Room bad_label = r;
  bad_label.objects[0].label = "dining_table";  // a living-room class
  CHECK_THROWS_WITH(atiss_room_files(bad_label), Catch::Contains("dining_table") && Catch::Contains("gen_room#3"));
  Room nan = r;
  nan.objects[1].obb.cx = NAN;
  CHECK_THROWS_WITH(atiss_room_files(nan), Catch::Contains("non-finite"));
}

TEST_CASE("compressed and stored boxes.npz hold the same arrays", "[data][atiss_write]") {
  Room r = l_room();
  AtissWriteOptions stored;
  stored.compress = false;
  const auto a = atiss_room_files(r).boxes_npz, b = atiss_room_files(r, stored).boxes_npz;
  CHECK(a.size() * 4 < b.size());  // the 256x256 room_layout compresses well
  NpzFile za = parse_npz(a, "compressed.npz"), zb = parse_npz(b, "stored.npz");
  CHECK(za.order == zb.order);
  for (const auto& k : zb.order) {
    INFO(k);
    CHECK(za.get(k).descr == zb.get(k).descr);
    CHECK(za.get(k).shape == zb.get(k).shape);
    CHECK(za.get(k).data == zb.get(k).data);
  }
  CHECK(atiss_room_files(r).boxes_npz == a);  // byte-reproducible
}
