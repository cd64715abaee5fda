// The "done when" measurements on the full shared data. Tagged [slow]
// and skipped unless CASLAYOUT_SHARED_DATA names the data folder (the one with
// ssr3dfront/ and 3dfront_raw/); tests never look for it on their own.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <set>

#include "data/csv_table.h"
#include "data/dataset_stats.h"
#include "data/json_cursor.h"
#include "data/room_loader.h"
#include "data/vocab.h"

using namespace caslayout::data;

namespace {
std::string shared() {
  const char* p = std::getenv("CASLAYOUT_SHARED_DATA");
  return p ? p : "";
}
}  // namespace

TEST_CASE("shared trees: zero errors, counts equal dataset_stats.txt / manifest, filter, masks", "[slow][data][shared]") {
  if (shared().empty()) {
    WARN("CASLAYOUT_SHARED_DATA is not set: skipping the shared-data measurements");
    return;
  }
  for (std::string tree : {"bedroom", "livingroom", "diningroom"}) {
    std::string dir = shared() + "/ssr3dfront/" + tree;
    LoadOptions o;
    o.verify_masks = true;
    LoadReport rep;
    auto t0 = std::chrono::steady_clock::now();
    std::vector<Room> rooms = load_rooms(dir, o, &rep);
    double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    INFO(tree);
    CHECK(rep.skipped.empty());
    JsonCursor stats = JsonCursor::parse_file(dir + "/dataset_stats.txt");
    DatasetStats ours = compute_stats(rooms, builtin_vocab(tree));
    JsonCursor cnt = stats.at("count_furniture");
    size_t total = 0;
    for (const auto& k : cnt.keys()) {
      CHECK(ours.count[k] == static_cast<size_t>(cnt.at(k).as_int()));
      total += cnt.at(k).as_int();
    }
    CHECK(ours.objects == total);
    auto bt = stats.at("bounds_translations").as_doubles(6), bs = stats.at("bounds_sizes").as_doubles(6);
    for (int k = 0; k < 6; ++k) {
      CHECK(static_cast<float>(ours.bounds_translations[k]) == static_cast<float>(bt[k]));
      CHECK(static_cast<float>(ours.bounds_sizes[k]) == static_cast<float>(bs[k]));
    }
    CsvTable man = read_csv(dir + "/room_manifest.csv", true);
    std::map<std::string, size_t> split_ref;
    for (size_t i = 0; i < man.rows.size(); ++i) split_ref[man.rows[i][man.column("split")]]++;
    CHECK(ours.rooms_per_split == split_ref);
    double lo = 1;
    for (const auto& [uid, a] : rep.mask_agreement) lo = std::min(lo, a);
    CHECK(lo >= 0.995);
    LoadOptions f;
    f.filter = "atiss";
    std::set<std::string> pass, ref;
    for (const auto& r : load_rooms(dir, f)) pass.insert(r.uid);
    std::ifstream is(dir + "/strict_filter_pass.txt");
    for (std::string l; std::getline(is, l);)
      if (!l.empty()) ref.insert(l);
    CHECK(pass == ref);
    std::cout << tree << ": " << rooms.size() << " rooms, " << ours.objects << " objects, " << rep.skipped.size()
              << " skipped, filter " << pass.size() << "/" << ref.size() << ", min mask agreement " << lo
              << ", load+verify " << secs << " s\n";
  }
}

TEST_CASE("shared bedroom tree loads in <= 2 s; chairs face tables", "[slow][data][shared]") {
  if (shared().empty()) {
    WARN("CASLAYOUT_SHARED_DATA is not set: skipping");
    return;
  }
  auto t0 = std::chrono::steady_clock::now();
  std::vector<Room> rooms = load_rooms(shared() + "/ssr3dfront/bedroom");
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  CHECK(rooms.size() == 906);
  CHECK(secs <= 2.0);
  int pairs = 0, facing = 0;
  for (std::string tree : {"livingroom", "diningroom"})
    for (const auto& r : load_rooms(shared() + "/ssr3dfront/" + tree))
      for (const auto& c : r.objects) {
        if (c.label != "dining_chair") continue;
        for (const auto& t : r.objects) {
          if (t.label != "dining_table") continue;
          double dx = t.obb.cx - c.obb.cx, dy = t.obb.cy - c.obb.cy;
          if (std::hypot(dx, dy) > 1.5) continue;
          auto v = c.obb.axis_y();
          ++pairs;
          facing += v[0] * dx + v[1] * dy > 0;
        }
      }
  CHECK(facing >= 0.9 * pairs);
  std::cout << "bedroom tree: 906 rooms in " << secs << " s; dining chairs facing a table within 1.5 m: " << facing
            << " / " << pairs << "\n";
}

TEST_CASE("shared raw houses: bedrooms, living and dining rooms with doors and windows", "[slow][data][shared]") {
  if (shared().empty()) {
    WARN("CASLAYOUT_SHARED_DATA is not set: skipping");
    return;
  }
  LoadOptions o;
  o.models_csv = shared() + "/3dfront_raw/Models.csv";
  o.categories_csv = shared() + "/3dfront_raw/ModelCategoryMapping.csv";
  LoadReport rep;
  std::vector<Room> rooms = load_rooms(shared() + "/3dfront_raw/houses", o, &rep);
  CHECK(rep.skipped.empty());
  std::map<std::string, int> types;
  int doors = 0, windows = 0, with_openings = 0;
  for (const auto& r : rooms) {
    types[r.room_type]++;
    int n = 0;
    for (const auto& e : r.elements) {
      doors += e.kind == ElementKind::Door;
      windows += e.kind == ElementKind::Window;
      n += e.kind != ElementKind::Wall;
    }
    with_openings += n > 0;
  }
  CHECK(types["bedroom"] >= 10);
  CHECK(types["livingroom"] >= 10);
  CHECK(types["diningroom"] >= 1);
  std::cout << "raw: " << rooms.size() << " rooms (" << types["bedroom"] << " bedrooms, " << types["livingroom"]
            << " living, " << types["diningroom"] << " dining), " << doors << " doors, " << windows << " windows, "
            << with_openings << " rooms with openings\n";
}
