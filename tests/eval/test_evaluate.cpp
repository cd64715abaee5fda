#include <catch2/catch.hpp>
#include <cmath>

#include "core/error.h"
#include <fstream>

#include "data/vocab.h"
#include "eval/evaluate.h"
#include "eval/metric_relations.h"
#include "eval/report_table.h"
#include "eval/room_sets.h"
#include "eval_rooms.h"
#include "relation/relation_config.h"

using namespace caslayout;
using namespace caslayout::eval;
using namespace caslayout::eval::testing;

namespace {
// Eight bedrooms with a bed, a nightstand and a wardrobe placed by k.
std::vector<data::Room> bedrooms(const std::string& prefix, int n, double jitter) {
  std::vector<data::Room> rooms;
  for (int k = 0; k < n; ++k) {
    double s = jitter * ((k % 4) - 1.5);
    rooms.push_back(room(prefix + std::to_string(k), rect(-2, -1.8, 2, 1.8),
                         {obj("double_bed", box(-0.5 + s, 0, 1.0, 0.9, 0.3)), obj("nightstand", box(0.8 + s, -1.4, 0.25, 0.2, 0.3)),
                          obj("wardrobe", box(1.6, 0.5, 0.3, 0.6, 1.0, 1.5707963))}));
  }
  return rooms;
}
const MetricRow* find(const EvalReport& r, const std::string& key) {
  for (const auto& row : r.rows)
    if (row.key == key) return &row;
  return nullptr;
}
}  // namespace

TEST_CASE("evaluate: every metric row, a set against itself, and the JSON", "[eval][evaluate]") {
  const auto& v = data::builtin_vocab("bedroom");
  auto real = bedrooms("r", 8, 0.1);
  auto gen = real;
  EvalInputs in;
  in.real = &real, in.gen = &gen, in.vocab = &v;
  in.real_source = "real", in.gen_source = "gen";
  EvalConfig cfg;
  cfg.sca.seeds = 2;
  cfg.sca.epochs = 5;
  cfg.kid_subsets = 5;
  EvalReport rep = evaluate(in, cfg);
  CHECK(rep.room_type == "bedroom");
  for (const char* key : {"tkl", "fd_occ", "kid_occ", "sca", "iou_aabb", "iou_obb", "r_out", "r_out_exact", "r_walk",
                          "r_walk_ps", "openings", "compliance", "diversity_nearest", "diversity_group"})
    CHECK(find(rep, key) != nullptr);
  CHECK(find(rep, "tkl")->gen == 0.0);
  CHECK(find(rep, "fd_occ")->gen == Approx(0.0).margin(1e-9));
  CHECK(find(rep, "fd_occ")->substitute);
  CHECK_FALSE(find(rep, "tkl")->substitute);
  // Per-layout metrics of identical sets agree with the reference column.
  CHECK(find(rep, "iou_obb")->gen == find(rep, "iou_obb")->real);
  CHECK(find(rep, "r_walk")->gen == find(rep, "r_walk")->real);
  CHECK(find(rep, "diversity_nearest")->gen == Approx(1.0));
  CHECK(std::isnan(find(rep, "openings")->gen));  // no doors or windows
  CHECK(std::isnan(find(rep, "compliance")->gen));  // no extractor given
  CHECK(rep.json["format"] == "caslayout-metrics");
  CHECK(rep.json["metrics"]["tkl"]["value"] == 0.0);
  CHECK(rep.json["metrics"]["openings"]["value"].is_null());
  CHECK(rep.json["details"]["sca"]["per_seed"].size() == 2);
  std::string table = format_report(rep, "generated", "real");
  CHECK(table.find("FD_occ *") != std::string::npos);
  CHECK(table.find("not comparable") != std::string::npos);
  CHECK(table.find("0.95 / 0.26") != std::string::npos);  // the paper's bedroom TKL
}

TEST_CASE("evaluate: a subset of metrics, a shifted set, bad inputs", "[eval][evaluate]") {
  const auto& v = data::builtin_vocab("bedroom");
  auto real = bedrooms("r", 8, 0.1);
  auto gen = bedrooms("g", 8, 0.6);
  EvalInputs in;
  in.real = &real, in.gen = &gen, in.vocab = &v;
  EvalConfig cfg;
  cfg.metrics = parse_metric_list("fd,tkl");
  EvalReport rep = evaluate(in, cfg);
  CHECK(rep.rows.size() == 3);  // fd_occ, tkl, count_kl
  CHECK(find(rep, "fd_occ")->gen > 0.01);
  CHECK(find(rep, "tkl")->gen == Approx(0.0).margin(1e-12));  // same object lists
  CHECK(find(rep, "count_kl")->gen == Approx(0.0).margin(1e-12));
  CHECK(find(rep, "tkl_test") == nullptr);
  // With a test part of the real set, FD and TKL are also given against it alone.
  std::vector<data::Room> test_part(gen.begin(), gen.begin() + 4);
  in.real_test = &test_part;
  EvalReport with_test = evaluate(in, cfg);
  CHECK(with_test.rows.size() == 5);
  CHECK(find(with_test, "fd_occ_test")->gen < find(with_test, "fd_occ")->gen);
  CHECK(find(with_test, "tkl_test")->gen == Approx(0.0).margin(1e-12));
  in.real_test = nullptr;
  CHECK_THROWS_AS(parse_metric_list("tkl,fid"), InputError);
  std::vector<data::Room> none;
  in.gen = &none;
  CHECK_THROWS_AS(evaluate(in, cfg), InputError);
  auto living = bedrooms("l", 2, 0);
  for (auto& r : living) r.room_type = "livingroom";
  in.gen = &living;
  CHECK_THROWS_AS(evaluate(in, cfg), InputError);
}

TEST_CASE("relation compliance of a room against its own graph is complete", "[eval][relations]") {
  auto cfg = relation::load_relation_config(std::string(CASLAYOUT_SOURCE_DIR) + "/configs/relations/bedroom.json");
  relation::RelationExtractor ex(cfg);
  auto rooms = bedrooms("r", 3, 0.2);
  ComplianceTally t = self_compliance(rooms, ex);
  CHECK(t.rooms == 3);
  REQUIRE(t.report.overall().total > 0);
  CHECK(t.report.overall().satisfied == t.report.overall().total);
  // The graph of room 0 scored on a room whose nightstand moved away from the bed
  // loses edges.
  relation::RelationGraph g = ex.extract(rooms[0], relation::GraphKind::Sparse);
  std::vector<data::Room> moved = {rooms[0]};
  moved[0].objects[1].obb.cx = -1.7;
  moved[0].objects[1].obb.cy = 1.5;
  ComplianceTally m = relation_compliance(moved, {&g}, ex);
  CHECK(m.report.overall().satisfied < m.report.overall().total);
  ComplianceTally skip = relation_compliance(moved, {nullptr}, ex);
  CHECK(skip.rooms_without_graph == 1);
}

TEST_CASE("room set specs: PATH[:SPLITS]", "[eval][rooms]") {
  auto s = parse_room_set("/data/bedroom:train+test", "--real");
  CHECK(s.path == "/data/bedroom");
  CHECK(s.splits == std::vector<std::string>{"train", "test"});
  CHECK(s.text() == "/data/bedroom:train+test");
  CHECK(parse_room_set("/data/bedroom", "--real").splits.empty());
  CHECK(parse_room_set("/odd:dir/rooms", "--real").path == "/odd:dir/rooms");
  CHECK_THROWS_AS(parse_room_set("/data/bedroom:tset", "--real"), InputError);
  CHECK_THROWS_AS(parse_room_set("", "--real"), InputError);
}

TEST_CASE("room sets load canonical JSON, filter splits and sort by uid", "[eval][rooms]") {
  std::string path = std::string(CASLAYOUT_SOURCE_DIR) + "/tests/fixtures/eval/three_bedrooms.json";
  auto set = load_room_set(parse_room_set(path + ":train", "--real"), data::LoadOptions{}, "--real");
  CHECK(set.room_type == "bedroom");
  REQUIRE(set.rooms.size() == 2);
  CHECK(set.rooms[0].uid < set.rooms[1].uid);
  CHECK_THROWS_AS(load_room_set(parse_room_set(path + ":val", "--real"), data::LoadOptions{}, "--real"), InputError);
}

TEST_CASE("evaluate on the bundled samples: train against test", "[eval][evaluate][samples]") {
  const std::string root = std::string(CASLAYOUT_SOURCE_DIR) + "/samples";
  auto real = load_room_set(parse_room_set(root + "/ssr3dfront/bedroom:train", "--real"), data::LoadOptions{}, "--real");
  auto gen = load_room_set(parse_room_set(root + "/ssr3dfront/bedroom:test", "--gen"), data::LoadOptions{}, "--gen");
  REQUIRE(real.room_type == "bedroom");
  auto rcfg = relation::load_relation_config(root + "/../configs/relations/bedroom.json");
  relation::RelationExtractor ex(rcfg);
  EvalInputs in;
  in.real = &real.rooms, in.gen = &gen.rooms, in.vocab = &data::builtin_vocab("bedroom");
  in.extractor = &ex;
  in.gen_graphs_self = true;
  EvalConfig cfg;
  cfg.metrics = parse_metric_list("tkl,fd,kid,iou,out,walk,relations,diversity");
  cfg.kid_subsets = 10;
  EvalReport rep = evaluate(in, cfg);
  // Two real splits differ a little, never by nothing and never wildly.
  CHECK(find(rep, "tkl")->gen > 0.0);
  CHECK(find(rep, "tkl")->gen < 2.0);
  CHECK(find(rep, "fd_occ")->gen > 0.0);
  for (const char* k : {"r_walk", "r_walk_ps"}) {
    CHECK(find(rep, k)->gen > 0.6);
    CHECK(find(rep, k)->gen <= 1.0);
  }
  for (const char* k : {"r_out", "r_out_exact", "iou_aabb"}) {
    CHECK(find(rep, k)->gen >= 0.0);
    CHECK(find(rep, k)->gen < 0.5);
  }
  CHECK(find(rep, "compliance")->gen == 1.0);
  CHECK(find(rep, "compliance")->real == 1.0);
}

TEST_CASE("door/window overlap of the bundled raw 3D-FRONT bedrooms", "[eval][openings][samples]") {
  const std::string raw = std::string(CASLAYOUT_SOURCE_DIR) + "/samples/3dfront_raw";
  data::LoadOptions opt;
  opt.room_type = "bedroom";
  opt.models_csv = raw + "/Models.csv";
  opt.categories_csv = raw + "/ModelCategoryMapping.csv";
  auto set = load_room_set(parse_room_set(raw + "/houses", "--real"), opt, "--real");
  REQUIRE(!set.rooms.empty());
  auto t = openings_overlap(set.rooms);
  CHECK(t.n_doors > 0);
  CHECK(t.n_windows > 0);
  CHECK(t.all >= 0.0);
  CHECK(t.all < 0.5);
}
