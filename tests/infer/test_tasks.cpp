// The sampling applications: what each task keeps exactly, graphs, edits, floor plans.
#include <catch2/catch.hpp>

#include <algorithm>
#include <fstream>
#include <tuple>

#include "core/error.h"
#include "data/polygon.h"
#include "infer/floor_plan_input.h"
#include "infer/pipeline.h"
#include "infer/tasks.h"
#include "relation/compliance.h"
#include "relation/graph_json.h"
#include "relation/relation_config.h"
#include "tests/infer/test_pipeline_util.h"
#include "tests/test_util.h"

using namespace caslayout;
using namespace caslayout::infer;
using diffusion::StageId;

namespace {

PipelineOptions options(int steps = 6) {
  PipelineOptions opt;
  opt.sampler = diffusion::sampler_preset("unipc");
  opt.sampler.num_steps = steps;
  opt.seed = 11;
  opt.batch = 3;
  return opt;
}

std::vector<std::tuple<std::string, double, double, double>> size_multiset(const data::Room& r) {
  std::vector<std::tuple<std::string, double, double, double>> v;
  for (const auto& o : r.objects) v.emplace_back(o.label, o.obb.hx, o.obb.hy, o.obb.hz);
  std::sort(v.begin(), v.end());
  return v;
}

relation::RelationExtractor extractor() {
  return relation::RelationExtractor(
      relation::load_relation_config(std::string(CASLAYOUT_SOURCE_DIR) + "/configs/relations/bedroom.json"));
}

}  // namespace

TEST_CASE("tasks: rearrange keeps the object multiset and sizes exactly, runs S3 and S4 only", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  TaskInput ti;
  ti.task = Task::Rearrange;
  ti.rooms = testing::sample_bedrooms("test", 3);
  ti.samples_per_room = 2;
  PipelineOptions opt = options();
  opt.first = task_first_stage(Task::Rearrange);
  auto res = run_pipeline(ms, make_requests(ti), opt);
  REQUIRE(res.rooms.size() == 6);
  for (size_t k = 0; k < res.rooms.size(); ++k) {
    const data::Room& src = ti.rooms[k / 2];
    CHECK(size_multiset(res.rooms[k]) == size_multiset(src));
  }
  REQUIRE(res.timings.size() == 2);
  CHECK(res.timings[0].stage == StageId::RelationLatent);
  CHECK(res.timings[1].stage == StageId::Box);
  // Positions are sampled, not copied.
  bool moved = false;
  for (size_t i = 0; i < ti.rooms[0].objects.size(); ++i)
    moved |= res.rooms[0].objects[i].obb.cx != ti.rooms[0].objects[i].obb.cx;
  CHECK(moved);
}

TEST_CASE("tasks: complete keeps the given objects' attributes exactly and may add more", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  relation::RelationExtractor ex = extractor();
  TaskInput ti;
  ti.task = Task::Complete;
  ti.rooms = testing::sample_bedrooms("test", 3);
  ti.keep_objects = 2;
  ti.samples_per_room = 2;
  PipelineOptions opt = options();
  opt.extractor = &ex;
  opt.guidance_weight = 1.0;
  auto res = run_pipeline(ms, make_requests(ti), opt);
  REQUIRE(res.rooms.size() == 6);
  for (size_t k = 0; k < res.rooms.size(); ++k) {
    const data::Room& src = ti.rooms[k / 2];
    const data::Room& out = res.rooms[k];
    REQUIRE(out.objects.size() >= 2);
    for (size_t i = 0; i < 2; ++i) {
      const data::Obb &a = src.objects[i].obb, &b = out.objects[i].obb;
      CHECK(out.objects[i].label == src.objects[i].label);
      CHECK(out.objects[i].jid == src.objects[i].jid);
      CHECK((a.cx == b.cx && a.cy == b.cy && a.cz == b.cz && a.hx == b.hx && a.hy == b.hy && a.hz == b.hz &&
             a.theta == b.theta));
    }
    CHECK(static_cast<int>(out.objects.size()) <= ms.n_max());
  }
  // The guidance saw the kept objects' relations (a positive cross-entropy).
  CHECK(res.guidance_loss_first > 0);
  CHECK(res.guidance_loss_last > 0);
}

TEST_CASE("tasks: graph keeps the graph's objects in order; --no-complete adds none", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  relation::RelationExtractor ex = extractor();
  TaskInput ti;
  ti.task = Task::Graph;
  ti.rooms = testing::sample_bedrooms("test", 3);
  ti.graphs = graphs_from_rooms(ti.rooms, ex);
  ti.complete_graph = false;
  auto res = run_pipeline(ms, make_requests(ti), options());
  REQUIRE(res.rooms.size() == 3);
  for (size_t k = 0; k < 3; ++k) {
    REQUIRE(res.rooms[k].objects.size() == ti.rooms[k].objects.size());
    for (size_t i = 0; i < ti.rooms[k].objects.size(); ++i)
      CHECK(res.rooms[k].objects[i].label == ti.rooms[k].objects[i].label);
  }
  // S3 has nothing to generate: every latent comes from the graph.
  for (const auto& t : res.timings) CHECK(t.stage != StageId::RelationLatent);
  // The samples can be scored against their graphs (node i = object i).
  for (size_t k = 0; k < 3; ++k) CHECK_NOTHROW(relation::score_compliance(*ti.graphs[k], res.rooms[k], ex));

  // Completing the graph keeps its objects first and runs S3 for the added ones.
  ti.complete_graph = true;
  ti.samples_per_room = 2;
  auto res2 = run_pipeline(ms, make_requests(ti), options());
  for (size_t k = 0; k < res2.rooms.size(); ++k) {
    const data::Room& src = ti.rooms[k / 2];
    REQUIRE(res2.rooms[k].objects.size() >= src.objects.size());
    for (size_t i = 0; i < src.objects.size(); ++i) CHECK(res2.rooms[k].objects[i].label == src.objects[i].label);
  }
}

TEST_CASE("tasks: graph with room sizes keeps every object's size; no type or relation-latent stage runs", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  relation::RelationExtractor ex = extractor();
  TaskInput ti;
  ti.task = Task::Graph;
  ti.rooms = testing::sample_bedrooms("test", 2);
  ti.graphs = graphs_from_rooms(ti.rooms, ex);
  ti.complete_graph = false;
  ti.graph_room_sizes = true;
  auto res = run_pipeline(ms, make_requests(ti), options());
  REQUIRE(res.rooms.size() == 2);
  for (size_t k = 0; k < 2; ++k) {
    REQUIRE(res.rooms[k].objects.size() == ti.rooms[k].objects.size());
    for (size_t i = 0; i < ti.rooms[k].objects.size(); ++i) {
      const data::Obb& a = res.rooms[k].objects[i].obb;
      const data::Obb& b = ti.rooms[k].objects[i].obb;
      CHECK(res.rooms[k].objects[i].label == ti.rooms[k].objects[i].label);
      CHECK(a.hx == Approx(b.hx).margin(1e-6));
      CHECK(a.hy == Approx(b.hy).margin(1e-6));
      CHECK(a.hz == Approx(b.hz).margin(1e-6));
    }
  }
  for (const auto& t : res.timings) {
    CHECK(t.stage != StageId::Type);
    CHECK(t.stage != StageId::RelationLatent);
  }
  // A graph that is not the room's own cannot take the room's sizes.
  ti.graphs = {ti.graphs[0]};
  ti.rooms = {ti.rooms[0]};
  REQUIRE(ti.rooms[0].objects.size() >= 2);
  ti.rooms[0].objects.resize(1);
  CHECK(error_of([&] { make_requests(ti); }).find("not an object of this room") != std::string::npos);
}

TEST_CASE("tasks: a graph JSON (LLM form) with elements drives the sampler; bad graphs are errors", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  relation::RelationExtractor ex = extractor();
  const std::string text = R"({"object_list": ["double_bed_1", "nightstand_1", "nightstand_2", "wardrobe_1"],
    "element_list": ["wall_1", "wall_2"],
    "relationships": {"direction": [["nightstand_1", "double_bed_1", "left"], ["nightstand_2", "double_bed_1", "right"]],
                      "symmetry": [["nightstand_1", "nightstand_2", "symmetric"]],
                      "arch_distance": [["double_bed_1", "wall_1", "adjacent"], ["wardrobe_1", "wall_2", "attach"]]}})";
  auto g = relation::parse_graph_json(text, "graph.json", ex.rules());
  TaskInput ti;
  ti.task = Task::Graph;
  ti.rooms = testing::sample_bedrooms("test", 1);
  ti.graphs = {std::make_shared<relation::RelationGraph>(g.graph)};
  ti.samples_per_room = 2;
  auto res = run_pipeline(ms, make_requests(ti), options());
  REQUIRE(res.rooms.size() == 2);
  for (const auto& r : res.rooms) {
    REQUIRE(r.objects.size() >= 4);
    CHECK(r.objects[0].label == "double_bed");
    CHECK(r.objects[3].label == "wardrobe");
  }
  // Unknown classes are refused by the reader, naming the id.
  std::string bad = R"({"object_list": ["throne_1"], "relationships": {}})";
  CHECK(error_of([&] { relation::parse_graph_json(bad, "g.json", ex.rules()); }).find("throne") != std::string::npos);
  // An element the room does not have.
  const std::string text2 = R"({"object_list": ["double_bed_1"], "element_list": ["door_3"],
    "relationships": {"arch_distance": [["double_bed_1", "door_3", "adjacent"]]}})";
  ti.graphs = {std::make_shared<relation::RelationGraph>(relation::parse_graph_json(text2, "g2.json", ex.rules()).graph)};
  CHECK(error_of([&] { run_pipeline(ms, make_requests(ti), options()); }).find("door_3") != std::string::npos);
}

TEST_CASE("tasks: edit keeps the chosen attributes exactly and the object count", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  TaskInput ti;
  ti.task = Task::Edit;
  ti.rooms = testing::sample_bedrooms("test", 2);
  ti.keeps = {parse_edit_keep("all=type,size"), parse_edit_keep("0=position")};
  ti.samples_per_room = 2;
  auto res = run_pipeline(ms, make_requests(ti), options());
  for (size_t k = 0; k < res.rooms.size(); ++k) {
    const data::Room& src = ti.rooms[k / 2];
    const data::Room& out = res.rooms[k];
    REQUIRE(out.objects.size() == src.objects.size());
    for (size_t i = 0; i < src.objects.size(); ++i) {
      CHECK(out.objects[i].label == src.objects[i].label);
      CHECK(out.objects[i].obb.hx == src.objects[i].obb.hx);
      CHECK(out.objects[i].obb.hz == src.objects[i].obb.hz);
    }
    CHECK(out.objects[0].obb.cx == src.objects[0].obb.cx);
    CHECK(out.objects[0].obb.cy == src.objects[0].obb.cy);
  }
  CHECK(error_of([] { parse_edit_keep("0=colour"); }).find("colour") != std::string::npos);
  CHECK(error_of([] { parse_edit_keep("size"); }).find("--keep") != std::string::npos);
  ti.keeps = {parse_edit_keep("throne=all")};
  CHECK(error_of([&] { make_requests(ti); }).find("throne") != std::string::npos);
}

TEST_CASE("tasks: polygon floor plans with doors and windows", "[infer]") {
  const std::string d = testing::scratch_dir("floor_plans");
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(d + "/" + name) << text;
    return d + "/" + name;
  };
  // Clockwise on purpose: the reader turns it counter-clockwise.
  std::string p = write("studio.json", R"({"format": "caslayout-floor-plan", "uid": "studio",
      "polygon": [[-2, -1.5], [-2, 1.5], [2, 1.5], [2, -1.5]],
      "doors": [{"from": [-0.5, 1.5], "to": [0.4, 1.5]}],
      "windows": [{"from": [2, -0.8], "to": [2, 0.8], "bottom": 0.9, "top": 2.0}]})");
  REQUIRE(is_floor_plan_file(p));
  data::Room r = read_floor_plan(p, "bedroom");
  CHECK(r.uid == "studio");
  CHECK(data::signed_area(r.floor_polygon) > 0);
  int walls = 0, doors = 0, windows = 0;
  for (const auto& e : r.elements) {
    walls += e.kind == data::ElementKind::Wall, doors += e.kind == data::ElementKind::Door;
    windows += e.kind == data::ElementKind::Window;
    // The local +y axis points into the room.
    auto v = e.obb.axis_y();
    CHECK(data::point_in_polygon(r.floor_polygon, e.obb.cx + 0.1 * v[0], e.obb.cy + 0.1 * v[1]));
  }
  CHECK(walls == 4);
  CHECK(doors == 1);
  CHECK(windows == 1);
  // It samples.
  TaskInput ti;
  ti.rooms = {r};
  auto res = run_pipeline(testing::tiny_models(), make_requests(ti), options());
  REQUIRE(res.rooms.size() == 1);
  CHECK(res.rooms[0].uid == "studio#0");
  CHECK(res.rooms[0].elements.size() == 6);

  std::string two = write("two.json", R"({"polygon": [[0, 0], [1, 0]]})");
  std::string e = error_of([&] { read_floor_plan(two, "bedroom"); });
  CHECK(e.find("two.json") != std::string::npos);
  CHECK(e.find("at least 3 points") != std::string::npos);
  std::string off = write("off.json", R"({"polygon": [[0, 0], [3, 0], [3, 3], [0, 3]], "doors": [{"from": [1, 1], "to": [2, 1]}]})");
  CHECK(error_of([&] { read_floor_plan(off, "bedroom"); }).find("/doors/0") != std::string::npos);
  std::string key = write("key.json", R"({"polygon": [[0, 0], [3, 0], [3, 3]], "dors": []})");
  CHECK(error_of([&] { read_floor_plan(key, "bedroom"); }).find("dors") != std::string::npos);
}
