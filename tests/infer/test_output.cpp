// write_samples end to end: the files of each format, JSON and ATISS round
// trips exact to float precision, PNGs that decode to the renders, contact
// sheets, bad options and unwritable folders that leave nothing behind.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "core/error.h"
#include "data/file_util.h"
#include "data/image_io.h"
#include "data/render.h"
#include "data/room_json.h"
#include "data/room_loader.h"
#include "data/vocab.h"
#include "infer/sample_output.h"
#include "tests/infer/test_output_util.h"

using namespace caslayout;
using namespace caslayout::infer;
namespace fs = std::filesystem;

namespace {

std::set<std::string> tree_listing(const std::string& dir) {
  std::set<std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) out.insert(fs::relative(e.path(), dir).string());
  return out;
}

std::vector<data::Room> batch() {
  std::vector<data::Room> rooms;
  for (int k = 0; k < 3; ++k) {
    data::Room r = test::l_bedroom("gen_L#" + std::to_string(k));
    r.objects[3].obb.theta += 0.3 * k;
    rooms.push_back(r);
  }
  for (auto& r : test::sample_rooms("bedroom", 2)) {
    r.uid += "#0";
    rooms.push_back(r);
  }
  return rooms;
}

float f(double v) { return static_cast<float>(v); }

void check_same_rooms(const data::Room& a, const data::Room& b, bool exact) {
  INFO(a.uid);
  CHECK(a.uid == b.uid);
  REQUIRE(a.objects.size() == b.objects.size());
  for (size_t i = 0; i < a.objects.size(); ++i) {
    const auto &x = a.objects[i].obb, &y = b.objects[i].obb;
    CHECK(a.objects[i].label == b.objects[i].label);
    CHECK(a.objects[i].jid == b.objects[i].jid);
    for (auto [p, q] : {std::pair{x.cx, y.cx}, {x.cy, y.cy}, {x.cz, y.cz}, {x.hx, y.hx}, {x.hy, y.hy}, {x.hz, y.hz},
                        {x.theta, y.theta}}) {
      if (exact) CHECK(p == q);
      else CHECK(f(p) == f(q));
    }
  }
}

}  // namespace

TEST_CASE("format room: JSON, PNG, OBJ per sample and one contact sheet", "[infer][output]") {
  const data::Vocab& vocab = data::builtin_vocab("bedroom");
  auto rooms = batch();
  OutputOptions opt;
  opt.out_dir = test::scratch_dir("output_room") + "/out/nested";  // created with its parent
  OutputReport rep = write_samples(rooms, vocab, opt);
  CHECK(rep.files.size() == rooms.size() * 4 + 1);
  std::set<std::string> want = {"contact_sheet.png"};
  for (const char* s : {"gen_L_0", "gen_L_1", "gen_L_2"})
    for (const char* ext : {".json", ".png", ".obj", ".mtl"}) want.insert(std::string(s) + ext);
  auto listing = tree_listing(opt.out_dir);
  for (const auto& w : want) CHECK(listing.count(w));
  CHECK(listing.size() == rooms.size() * 4 + 1);  // no .tmp left
  for (const auto& p : rep.files) CHECK(fs::exists(p));

  for (size_t i = 0; i < rooms.size(); ++i) {
    std::string stem = rooms[i].uid;
    std::replace(stem.begin(), stem.end(), '#', '_');
    // The canonical JSON reads back exactly (doubles round-trip through the text).
    auto back = data::read_rooms_file(opt.out_dir + "/" + stem + ".json");
    REQUIRE(back.size() == 1);
    check_same_rooms(rooms[i], back[0], true);
    CHECK(back[0].floor_polygon == rooms[i].floor_polygon);
    CHECK(back[0].elements.size() == rooms[i].elements.size());
    // The PNG decodes to the render.
    data::Image png = data::read_png(opt.out_dir + "/" + stem + ".png");
    data::RenderOptions ro;
    ro.size = opt.render_px;
    data::Image ref = data::render_room(rooms[i], vocab, ro);
    CHECK(png.width == 256);
    CHECK(png.channels == 3);
    CHECK(png.pixels == ref.pixels);
  }
  // 5 tiles -> 3 columns x 2 rows of 256 px plus captions.
  data::Image sheet = data::read_png(opt.out_dir + "/contact_sheet.png");
  CHECK(sheet.width == 4 + 3 * (256 + 4));
  CHECK(sheet.height > 2 * (256 + 4));
  // The first caption is drawn: bright pixels under the first tile.
  int bright = 0;
  for (int row = 4 + 256; row < 4 + 256 + 18; ++row)
    for (int col = 4; col < 4 + 256; ++col) bright += sheet.at(row, col, 0) > 200;
  CHECK(bright > 50);
}

TEST_CASE("format atiss: room folders that data import reads back", "[infer][output]") {
  const data::Vocab& vocab = data::builtin_vocab("bedroom");
  auto rooms = batch();
  rooms[0].objects[0].jid = "jid-bed";
  OutputOptions opt;
  opt.out_dir = test::scratch_dir("output_atiss") + "/tree";
  opt.format = "atiss";
  opt.mesh = "glb";
  write_samples(rooms, vocab, opt);
  auto listing = tree_listing(opt.out_dir);
  for (const char* f : {"gen_L_0/boxes.npz", "gen_L_0/room_mask.png", "gen_L_0/rendered_scene_256.png",
                        "gen_L_0/gen_L_0.glb", "dataset_stats.txt", "bedroom_threed_front_splits.csv",
                        "contact_sheet.png"})
    CHECK(listing.count(f));
  data::LoadOptions lo;
  lo.verify_masks = true;
  data::LoadReport lr;
  auto back = data::load_rooms(opt.out_dir, lo, &lr);
  CHECK(lr.format == "atiss-tree");
  CHECK(lr.skipped.empty());
  REQUIRE(back.size() == rooms.size());
  std::map<std::string, const data::Room*> by_uid;
  for (const auto& r : back) by_uid[r.uid] = &r;
  for (const auto& r : rooms) {
    REQUIRE(by_uid.count(r.uid));
    check_same_rooms(r, *by_uid[r.uid], false);
    CHECK(by_uid[r.uid]->split == "test");
  }
  for (const auto& [uid, agree] : lr.mask_agreement) CHECK(agree == 1.0);
}

TEST_CASE("write_samples: contact sheets split past sheet_max; outputs can be turned off", "[infer][output]") {
  auto rooms = batch();
  OutputOptions opt;
  opt.out_dir = test::scratch_dir("output_sheets");
  opt.sheet_max = 2;
  opt.png = false;
  opt.mesh = "";
  opt.render_px = 64;
  write_samples(rooms, data::builtin_vocab("bedroom"), opt);
  auto listing = tree_listing(opt.out_dir);
  CHECK(listing.count("contact_sheet_000.png"));
  CHECK(listing.count("contact_sheet_002.png"));
  CHECK_FALSE(listing.count("contact_sheet_003.png"));
  CHECK_FALSE(listing.count("gen_L_0.png"));
  CHECK(listing.size() == rooms.size() + 3);
  data::Image last = data::read_png(opt.out_dir + "/contact_sheet_002.png");
  CHECK(last.width == 4 + 64 + 4);  // one tile
}

TEST_CASE("write_samples: bad options and bad samples give InputError and write nothing", "[infer][output]") {
  const data::Vocab& vocab = data::builtin_vocab("bedroom");
  auto rooms = batch();
  std::string root = test::scratch_dir("output_bad");
  auto attempt = [&](OutputOptions opt, const std::vector<data::Room>& rs, const char* needle) {
    opt.out_dir = root + "/out";
    CHECK_THROWS_WITH(write_samples(rs, vocab, opt), Catch::Contains(needle));
    CHECK_FALSE(fs::exists(root + "/out"));
  };
  OutputOptions o;
  o.format = "usd";
  attempt(o, rooms, "--format");
  o = {};
  o.mesh = "stl";
  attempt(o, rooms, "--mesh");
  o = {};
  o.render_px = 4;
  attempt(o, rooms, "--render-px");
  o = {};
  o.model_table = root + "/no_such_models.csv";
  attempt(o, rooms, "no_such_models.csv");
  auto nan = rooms;
  nan[2].objects[1].obb.hy = NAN;
  attempt({}, nan, "non-finite");
  auto unknown = rooms;
  unknown[1].objects[0].label = "dining_table";
  attempt({}, unknown, "dining_table");
  auto no_floor = rooms;
  no_floor[0].floor_polygon.clear();
  OutputOptions atiss;
  atiss.format = "atiss";
  attempt(atiss, no_floor, "floor polygon");
  OutputOptions empty_dir;
  CHECK_THROWS_AS(write_samples(rooms, vocab, empty_dir), InputError);
  // The same checks are available before sampling.
  OutputOptions early;
  early.out_dir = "x";
  CHECK_NOTHROW(check_output_options(early));
  early.mesh = "ply";
  CHECK_THROWS_WITH(check_output_options(early), Catch::Contains("--mesh"));
  early.mesh = "glb";
  early.model_table = root + "/missing.json";
  CHECK_THROWS_WITH(check_output_options(early), Catch::Contains("missing.json"));
  early.model_table = test::source_dir() + "/samples/3dfront_raw";
  CHECK_NOTHROW(check_output_options(early));
}

TEST_CASE("write_samples: an unwritable output leaves nothing behind", "[infer][output]") {
  const data::Vocab& vocab = data::builtin_vocab("bedroom");
  auto rooms = batch();
  std::string root = test::scratch_dir("output_unwritable");
  // Below a regular file: the folder cannot be created.
  data::write_file_atomic(root + "/a_file", std::string("x"));
  OutputOptions opt;
  opt.out_dir = root + "/a_file/out";
  CHECK_THROWS_WITH(write_samples(rooms, vocab, opt), Catch::Contains("a_file"));
  CHECK(tree_listing(root) == std::set<std::string>{"a_file"});
  // A write that fails half-way (the temporary of the third sample's PNG is
  // blocked by a folder): the files already written are removed again, and so
  // is the folder the call created.
  opt.out_dir = root + "/out";
  fs::create_directories(root + "/out/deep/gen_L_2.png.tmp/x");
  opt.out_dir = root + "/out/deep";
  CHECK_THROWS_WITH(write_samples(rooms, vocab, opt), Catch::Contains("gen_L_2.png"));
  CHECK(tree_listing(root + "/out") == std::set<std::string>{"deep", "deep/gen_L_2.png.tmp", "deep/gen_L_2.png.tmp/x"});
  // Into a fresh subfolder of that same place it works, and only that folder is added.
  opt.out_dir = root + "/out/deep/ok";
  CHECK(write_samples(rooms, vocab, opt).files.size() == rooms.size() * 4 + 1);
}

TEST_CASE("model retrieval: nearest size within the class, existing jids kept", "[infer][output][models]") {
  const data::Vocab& vocab = data::builtin_vocab("bedroom");
  const std::string tables = test::source_dir() + "/samples/3dfront_raw";
  data::ModelTable t = data::load_model_table(tables, vocab);
  CHECK(t.room_type == "bedroom");
  REQUIRE(t.by_class.count("double_bed"));
  REQUIRE(t.by_class.count("nightstand"));
  CHECK(t.by_class.at("nightstand").size() == 3);
  // The Models.csv file itself works too, and both forms give the same table.
  CHECK(data::load_model_table(tables + "/Models.csv", vocab).n_models == t.n_models);
  CHECK_THROWS_WITH(data::load_model_table(test::source_dir() + "/samples", vocab), Catch::Contains("Models.csv"));

  auto rooms = batch();
  for (auto& r : rooms)
    for (auto& o : r.objects) o.jid.clear();  // the real rooms come with their source jids
  rooms[0].objects[1].jid = "kept-jid";
  OutputOptions opt;
  opt.out_dir = test::scratch_dir("output_models");
  opt.model_table = tables;
  opt.png = opt.contact_sheet = false;
  opt.mesh = "";
  OutputReport rep = write_samples(rooms, vocab, opt);
  for (size_t i = 0; i < rooms.size(); ++i) {
    std::string stem = rooms[i].uid;
    std::replace(stem.begin(), stem.end(), '#', '_');
    auto back = data::read_rooms_file(opt.out_dir + "/" + stem + ".json")[0];
    for (size_t k = 0; k < back.objects.size(); ++k) {
      const auto& o = back.objects[k];
      INFO(rooms[i].uid << " object " << k << " " << o.label);
      if (i == 0 && k == 1) {
        CHECK(o.jid == "kept-jid");
        continue;
      }
      auto it = t.by_class.find(o.label);
      if (it == t.by_class.end()) {
        CHECK(o.jid.empty());
        continue;
      }
      // Brute force: no model of the class is nearer in half extents.
      double want[3] = {o.obb.hx, o.obb.hz, o.obb.hy}, best = 1e30;
      std::string best_jid;
      for (const auto& c : it->second) {
        double d = 0;
        for (int q = 0; q < 3; ++q) d += (c.half[q] - want[q]) * (c.half[q] - want[q]);
        if (d < best) best = d, best_jid = c.jid;
      }
      CHECK(o.jid == best_jid);
    }
  }
  int missing = 0;
  for (const auto& r : rooms)
    for (const auto& o : r.objects) missing += o.jid.empty() && !t.by_class.count(o.label);
  CHECK(rep.models_missing == missing);
}

TEST_CASE("model retrieval with a feature-code table: codes first, else size", "[infer][output][models]") {
  const data::Vocab& vocab = data::builtin_vocab("bedroom");
  const std::string path = test::source_dir() + "/samples/featcodes/bedroom.json";
  data::FeatCodeTable t = data::load_featcodes(path);
  // Pick a bed model; an object with its codes but another model's size still lands in its cell.
  const data::FeatModel* bed = nullptr;
  for (const auto& m : t.models)
    if (m.label == "double_bed") {
      bed = &m;
      break;
    }
  REQUIRE(bed);
  data::Room r = test::l_bedroom("codes#0");
  for (auto& o : r.objects) o.jid.clear();
  r.objects[0].obb.hx = bed->half_size[0] * 1.1;  // not the model's own size
  std::vector<std::vector<std::vector<int>>> codes = {{bed->codes, {}, {}, {}}};
  OutputOptions opt;
  opt.out_dir = test::scratch_dir("output_featcodes");
  opt.model_table = path;
  opt.feat_codes = &codes;
  opt.png = opt.contact_sheet = false;
  opt.mesh = "";
  OutputReport rep = write_samples({r}, vocab, opt);
  CHECK(rep.models_by_code == 1);
  CHECK(rep.models_by_size + rep.models_missing == 3);
  auto back = data::read_rooms_file(opt.out_dir + "/codes_0.json")[0];
  const data::FeatModel* got = t.find(back.objects[0].jid);
  REQUIRE(got);
  CHECK(got->label == "double_bed");
  CHECK(got->codes == bed->codes);
  for (size_t k = 1; k < back.objects.size(); ++k) {
    const auto& o = r.objects[k];
    data::Retrieval want = data::retrieve_model(t, o.label, {o.obb.hx, o.obb.hy, o.obb.hz}, {});
    CHECK(back.objects[k].jid == (want.model ? want.model->jid : std::string()));
  }
  // A table of another room type is refused before anything is written.
  opt.out_dir = test::scratch_dir("output_featcodes_bad") + "/out";
  opt.model_table = test::source_dir() + "/samples/featcodes/livingroom.json";
  opt.feat_codes = nullptr;
  if (fs::exists(opt.model_table)) {
    CHECK_THROWS_WITH(write_samples({r}, vocab, opt), Catch::Contains("livingroom"));
    CHECK_FALSE(fs::exists(opt.out_dir));
  }
}

TEST_CASE("write_samples timing: 64 real bedrooms per format", "[infer][output][bench]") {
  const data::Vocab& vocab = data::builtin_vocab("bedroom");
  auto rooms = test::sample_rooms("bedroom", 64);
  for (auto& r : rooms) r.uid += "#0";
  struct Case {
    const char* name;
    std::string format, mesh;
    bool png, sheet;
  };
  for (const Case& c : {Case{"json only", "room", "", false, false}, Case{"json+png", "room", "", true, false},
                        Case{"json+png+sheet+obj", "room", "obj", true, true},
                        Case{"json+png+sheet+glb", "room", "glb", true, true},
                        Case{"atiss+png+sheet+obj", "atiss", "obj", true, true}}) {
    OutputOptions opt;
    opt.out_dir = test::scratch_dir("output_bench");
    opt.format = c.format;
    opt.mesh = c.mesh;
    opt.png = c.png;
    opt.contact_sheet = c.sheet;
    auto t0 = std::chrono::steady_clock::now();
    OutputReport rep = write_samples(rooms, vocab, opt);
    double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    uint64_t bytes = 0;
    for (const auto& f : rep.files) bytes += fs::file_size(f);
    WARN(c.name << ": " << rep.files.size() << " files, " << bytes / 1024 << " KiB, " << ms << " ms ("
                << ms / rooms.size() << " ms per sample)");
  }
  // Where the PNG time goes: the render or the encoder.
  double render_ms = 0, encode_ms = 0;
  for (const auto& r : rooms) {
    auto t0 = std::chrono::steady_clock::now();
    data::Image img = data::render_room(r, vocab);
    auto t1 = std::chrono::steady_clock::now();
    auto bytes = data::encode_png(img);
    auto t2 = std::chrono::steady_clock::now();
    render_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
    encode_ms += std::chrono::duration<double, std::milli>(t2 - t1).count();
    CHECK(!bytes.empty());
  }
  WARN("per 256 px sample: render " << render_ms / rooms.size() << " ms, encode_png " << encode_ms / rooms.size()
                                    << " ms");
}
