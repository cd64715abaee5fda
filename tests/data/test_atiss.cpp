// ATISS trees and room folders (the embedded samples): counts against the
// tree's own manifest and split CSV, the ATISS filter against
// strict_filter_pass.txt, and the mask camera against room_mask.png.
#include <catch2/catch.hpp>

#include <fstream>
#include <functional>
#include <set>

#include "core/error.h"
#include "data/atiss_io.h"
#include "data/csv_table.h"
#include "data/file_util.h"
#include "data/image_io.h"
#include "data/npz_io.h"
#include "data/polygon.h"
#include "data/raster.h"
#include "data/room_loader.h"
#include "data/vocab.h"
#include "tests/data/data_test_util.h"

using namespace caslayout;
using namespace caslayout::data;

namespace {
std::set<std::string> read_lines(const std::string& path) {
  std::ifstream is(path);
  std::set<std::string> out;
  for (std::string l; std::getline(is, l);)
    if (!l.empty()) out.insert(l);
  return out;
}
const char* kTrees[] = {"bedroom", "livingroom", "diningroom"};
}  // namespace

TEST_CASE("sample trees load with zero errors and match their manifests", "[data][atiss]") {
  for (const char* tree : kTrees) {
    std::string dir = test::samples(std::string("ssr3dfront/") + tree);
    LoadReport rep;
    std::vector<Room> rooms = load_rooms(dir, {}, &rep);
    INFO(tree);
    CHECK(rep.format == "atiss-tree");
    CHECK(rep.room_type == tree);
    CHECK(rep.skipped.empty());
    CsvTable man = read_csv(dir + "/room_manifest.csv", true);
    REQUIRE(rooms.size() == man.rows.size());
    std::map<std::string, const Room*> by_uid;
    for (const auto& r : rooms) by_uid[r.uid] = &r;
    for (size_t i = 0; i < man.rows.size(); ++i) {
      const Room* r = by_uid.at(man.rows[i][man.column("scene_uid")]);
      CHECK(static_cast<double>(r->objects.size()) == man.number(i, man.column("n_objects")));
      CHECK(r->split == man.rows[i][man.column("split")]);
      CHECK(r->ceiling == Approx(man.number(i, man.column("ceiling_height"))));
      auto b = bounds(r->floor_polygon);
      CHECK(b[2] - b[0] == Approx(man.number(i, man.column("floor_extent_x"))).margin(1e-6));
      CHECK(b[3] - b[1] == Approx(man.number(i, man.column("floor_extent_z"))).margin(1e-6));
      // One wall per floor edge, all inside the outline's bounds.
      CHECK(r->elements.size() == r->floor_polygon.size());
    }
  }
}

TEST_CASE("--filter atiss reproduces strict_filter_pass.txt", "[data][atiss][filter]") {
  for (const char* tree : kTrees) {
    std::string dir = test::samples(std::string("ssr3dfront/") + tree);
    LoadOptions o;
    o.filter = "atiss";
    LoadReport rep;
    std::vector<Room> rooms = load_rooms(dir, o, &rep);
    std::set<std::string> ours;
    for (const auto& r : rooms) ours.insert(r.uid);
    INFO(tree);
    CHECK(ours == read_lines(dir + "/strict_filter_pass.txt"));
    CHECK(rooms.size() + rep.filtered.size() == rep.candidates);
  }
}

TEST_CASE("the floor raster reproduces room_mask.png (ATISS camera: +x right, +z down)", "[data][atiss][raster]") {
  // An L-shaped bedroom: the cut-out corner is x < -1.05, z < 0.65 (top-left of the image).
  std::string dir = test::samples("ssr3dfront/bedroom/1e4c1b89-895e-4663-9469-f2e837fb39fd_MasterBedroom-118594");
  Image png = read_mask_png(dir + "/room_mask.png");
  REQUIRE(png.width == 256);
  auto pixel = [](double x, double z) {  // row, col of the pixel whose centre is nearest (x, z)
    double px = 6.2 / 256;
    return std::pair<int, int>{static_cast<int>(std::lround((z + 3.1) / px - 0.5)),
                               static_cast<int>(std::lround((x + 3.1) / px - 0.5))};
  };
  auto [r0, c0] = pixel(-2.0, -1.0);  // in the cut-out: not floor
  auto [r1, c1] = pixel(-2.0, 1.2);   // same x, +z: floor, lower half of the image
  auto [r2, c2] = pixel(2.0, -1.0);   // +x, -z: floor, upper right
  CHECK(png.at(r0, c0) == 0);
  CHECK(png.at(r1, c1) == 255);
  CHECK(png.at(r2, c2) == 255);
  CHECK(r1 > 127);
  AtissRoomOptions ao;
  ao.room_type = "bedroom";
  ao.verify_mask = true;
  AtissRoomResult res = read_atiss_room(dir, ao);
  CHECK(res.room.floor_polygon.size() == 6);
  CHECK(res.mask_agreement >= 0.995);
  Mask ours = rasterize_floor(res.room.floor_polygon, 256, 3.1);
  CHECK(ours.pixels[r0 * 256 + c0] == 0);
  CHECK(ours.pixels[r1 * 256 + c1] == 255);
}

TEST_CASE("every sample room_mask.png agrees with the rasterised floor on >= 99.5% of pixels", "[data][atiss][raster]") {
  for (const char* tree : kTrees) {
    LoadOptions o;
    o.verify_masks = true;
    LoadReport rep;
    load_rooms(test::samples(std::string("ssr3dfront/") + tree), o, &rep);
    REQUIRE(!rep.mask_agreement.empty());
    for (const auto& [uid, a] : rep.mask_agreement) {
      INFO(uid);
      CHECK(a >= 0.995);
    }
  }
}

TEST_CASE("a single ATISS room folder is detected and read", "[data][atiss]") {
  std::string dir = test::samples("ssr3dfront/diningroom");
  std::string first = list_directory(dir)[0];
  LoadReport rep;
  std::vector<Room> rooms = load_rooms(dir + "/" + first, {}, &rep);
  CHECK(rep.format == "atiss-room");
  REQUIRE(rooms.size() == 1);
  CHECK(rooms[0].uid == first);
  CHECK_FALSE(rooms[0].objects.empty());
}

TEST_CASE("bad room folders are skipped with a reason, or fatal with strict", "[data][atiss]") {
  std::string tree = test::scratch_dir("atiss_bad_tree");
  std::string src = test::samples("ssr3dfront/bedroom");
  std::vector<std::string> rooms;
  for (const auto& n : list_directory(src))
    if (is_directory(src + "/" + n) && rooms.size() < 4) rooms.push_back(n);
  for (const auto& n : rooms) {
    std::filesystem::create_directories(tree + "/" + n);
    std::filesystem::copy_file(src + "/" + n + "/boxes.npz", tree + "/" + n + "/boxes.npz");
  }
  std::filesystem::copy_file(src + "/bedroom_threed_front_splits.csv", tree + "/bedroom_threed_front_splits.csv");
  // Room 1: truncated archive. Room 2: a wrong dtype for sizes. Room 3: NaN in translations.
  auto npz = [&](int i) { return tree + "/" + rooms[i] + "/boxes.npz"; };
  auto bytes = read_binary_file(npz(1));
  bytes.resize(bytes.size() / 2);
  write_file_atomic(npz(1), bytes);
  NpzFile z = read_npz(npz(2));
  std::vector<std::pair<std::string, NpyArray>> arrays;
  for (const auto& k : z.order) arrays.push_back({k, z.get(k)});
  for (auto& [k, a] : arrays)
    if (k == "sizes") a = make_npy_i8(a.shape, std::vector<int64_t>(a.numel(), 1));
  write_file_atomic(npz(2), write_npz(arrays));
  NpzFile z3 = read_npz(npz(3));
  arrays.clear();
  for (const auto& k : z3.order) arrays.push_back({k, z3.get(k)});
  for (auto& [k, a] : arrays)
    if (k == "translations") {
      auto v = a.to_doubles();
      std::vector<float> f(v.begin(), v.end());
      f[1] = std::numeric_limits<float>::quiet_NaN();
      a = make_npy_f4(a.shape, f);
    }
  write_file_atomic(npz(3), write_npz(arrays));

  LoadOptions o;
  o.room_type = "bedroom";
  LoadReport rep;
  std::vector<Room> good = load_rooms(tree, o, &rep);
  CHECK(good.size() == 1);
  REQUIRE(rep.skipped.size() == 3);
  std::string all;
  for (const auto& s : rep.skipped) all += s.reason + "\n";
  CHECK_THAT(all, Catch::Contains("truncated"));
  CHECK_THAT(all, Catch::Contains("sizes: expected a float array, found dtype <i8"));
  CHECK_THAT(all, Catch::Contains("translations: non-finite value"));
  o.strict = true;
  CHECK_THROWS_AS(load_rooms(tree, o), InputError);
}
