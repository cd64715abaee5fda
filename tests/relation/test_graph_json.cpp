// Graph JSON in the paper's LLM/VLM output form, and the 3D-Front-Relationship
// record files: exact round trips, clear errors, sparsity warnings.
#include <catch2/catch.hpp>

#include "core/error.h"
#include "relation/graph_json.h"
#include "relation/graph_records.h"
#include "relation_test_util.h"

using namespace caslayout;
using namespace caslayout::relation;
using namespace caslayout::relation::test;

namespace {

const RelationExtractor& living() {
  static const RelationExtractor ex(config("livingroom"));
  return ex;
}

data::Room sample_room() {
  data::Room r = room(
      "livingroom",
      {obj("dining_table", 0, 0, 0.8, 0.45, 0, 0, 0.375, "t"),
       obj("dining_chair", 0, 0.75, 0.22, 0.25, kPi, 0, 0.45, "c"),
       obj("dining_chair", 0, -0.75, 0.22, 0.25, 0, 0, 0.45, "c"),
       obj("pendant_lamp", 0, 0, 0.3, 0.3, 0, 2.2, 0.2),
       obj("multi_seat_sofa", -2.5, 1.0, 1.0, 0.45, kPi / 2), obj("cabinet", 2.5, 1.5, 0.4, 0.3)},
      3.5, 2.5);
  r.elements.push_back(element(data::ElementKind::Door, -3.5, -1.5, 0.45, kPi / 2));
  r.elements.push_back(element(data::ElementKind::Window, 0, 2.5, 0.9, kPi, 0.9, 2.2));
  return r;
}

GraphJsonResult parse(const std::string& text, const GraphJsonOptions& opt = {}) {
  return parse_graph_json(text, "g.json", living().rules(), opt);
}

}  // namespace

TEST_CASE("graph json: an extracted graph round-trips exactly", "[relation]") {
  for (GraphKind kind : {GraphKind::Sparse, GraphKind::Dense}) {
    const RelationGraph g = living().extract(sample_room(), kind);
    for (bool swap : {false, true})
      for (bool prompt : {false, true}) {
        GraphJsonOptions opt;
        opt.swap_left_right = swap;
        opt.prompt_spelling = prompt;
        opt.check_sparsity = kind == GraphKind::Sparse;
        const std::string text = graph_to_json(g, opt);
        const GraphJsonResult back = parse(text, opt);
        CHECK(back.warnings.empty());
        CHECK(back.graph == g);
        CHECK(graph_to_json(back.graph, opt) == text);
      }
  }
}

TEST_CASE("graph json: the written form", "[relation]") {
  const RelationGraph g = living().extract(sample_room(), GraphKind::Sparse);
  const std::string text = graph_to_json(g);
  CHECK_THAT(text,
             Catch::Contains(
                 "\"object_list\": [\"dining_table_1\", \"dining_chair_2\", \"dining_chair_1\","));
  CHECK_THAT(text, Catch::Contains("\"element_list\": [\"wall_1\", \"wall_2\", \"wall_3\", "
                                   "\"wall_4\", \"door_1\", \"window_1\"]"));
  CHECK_THAT(text, Catch::Contains("[\"dining_chair_2\", \"dining_table_1\", \"front\"]"));
  CHECK_THAT(text, Catch::Contains("[\"dining_chair_2\", \"dining_table_1\", \"attach\"]"));
  CHECK_THAT(text, Catch::Contains("[\"pendant_lamp_1\", \"dining_table_1\", \"x_center\"]"));
  CHECK_THAT(text, Catch::Contains("\"symmetry\": [\n"));
  CHECK_THAT(text, Catch::Contains("[\"cabinet_1\", \"wall_2\", "));
  GraphJsonOptions prompt;
  prompt.prompt_spelling = true;
  const std::string ptext = graph_to_json(g, prompt);
  CHECK_THAT(ptext, Catch::Contains("\"attach to\"") && Catch::Contains("\"x-align\"") &&
                        Catch::Contains("\"yes\""));
}

TEST_CASE("graph json: reads the LLM and VLM forms with prompt spellings", "[relation]") {
  const std::string llm = R"({
    "object_list": ["dining_table_1", "dining_chair_1", "dining_chair_2"],
    "relationships": {
      "direction": [["dining_chair_1", "dining_table_1", "front"], ["dining_chair_2", "dining_table_1", "Behind"]],
      "distance": [["dining_chair_1", "dining_table_1", "attach to"]],
      "alignment": [["dining_chair_1", "dining_table_1", "x-align"], ["dining_chair_2", "dining_table_1", "edge-align"]],
      "symmetry": [["dining_chair_1", "dining_chair_2", "yes"]]
    }})";
  const GraphJsonResult r = parse(llm);
  CHECK(r.warnings.empty());
  const RelationGraph& g = r.graph;
  REQUIRE(g.nodes.size() == 3);
  CHECK(g.nodes[1].label == "dining_chair");
  CHECK(g.nodes[1].source == 1);
  CHECK(g.edges.size() == 6);
  CHECK(g.value(1, 0, Category::Distance) == int(Distance::Attach));
  CHECK(g.value(2, 0, Category::Direction) == int(Direction::Behind));
  CHECK(g.value(1, 2, Category::Symmetry) == int(Symmetry::Symmetric));

  const std::string vlm = R"({"step_1_objects": ["dining_table_1", "dining_chair_1"],
    "step_2_relationships": {"direction": [["dining_chair_1", "dining_table_1", "left"]]}})";
  GraphJsonOptions swap;
  swap.swap_left_right = true;  // the prompts' +X = right
  CHECK(parse(vlm, swap).graph.value(1, 0, Category::Direction) == int(Direction::Right));
  CHECK(parse(vlm).graph.value(1, 0, Category::Direction) == int(Direction::Left));
}

TEST_CASE("graph json: clear errors for unknown ids, classes, values and keys", "[relation]") {
  auto err = [](const std::string& text) {
    try {
      parse(text);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK_THAT(err(R"({"object_list": ["sofa_1"]})"),
             Catch::Contains("/object_list/0") && Catch::Contains("unknown class \"sofa\""));
  CHECK_THAT(err(R"({"object_list": ["armchair"]})"),
             Catch::Contains("expected an object id \"<class>_<k>\""));
  CHECK_THAT(err(R"({"object_list": ["armchair_1", "armchair_1"]})"),
             Catch::Contains("duplicate id"));
  CHECK_THAT(
      err(R"({"object_list": ["armchair_1"], "relationships": {"direction": [["armchair_1", "armchair_2", "left"]]}})"),
      Catch::Contains("g.json: /relationships/direction/0/1: unknown id \"armchair_2\""));
  CHECK_THAT(
      err(R"({"object_list": ["armchair_1", "armchair_2"], "relationships": {"direction": [["armchair_1", "armchair_2", "north"]]}})"),
      Catch::Contains("/relationships/direction/0/2: unknown direction value \"north\"") &&
          Catch::Contains("left, right"));
  CHECK_THAT(
      err(R"({"object_list": ["armchair_1", "armchair_2"], "relationships": {"colour": []}})"),
      Catch::Contains("/relationships/colour: unknown key"));
  CHECK_THAT(err(R"({"object_list": ["armchair_1"], "extra": 1})"),
             Catch::Contains("/extra: unknown key"));
  CHECK_THAT(
      err(R"({"object_list": ["armchair_1", "armchair_2"], "relationships": {"distance": [["armchair_1", "armchair_2"]]}})"),
      Catch::Contains("expected a triplet of strings"));
  CHECK_THAT(
      err(R"({"object_list": ["armchair_1"], "relationships": {"distance": [["armchair_1", "armchair_1", "adjacent"]]}})"),
      Catch::Contains("cannot relate to itself"));
  CHECK_THAT(
      err(R"({"object_list": ["armchair_1", "armchair_2"], "relationships": {"distance": [["armchair_1", "armchair_2", "adjacent"], ["armchair_1", "armchair_2", "distant"]]}})"),
      Catch::Contains("/relationships/distance/1: conflicts with /relationships/distance/0"));
  CHECK_THAT(
      err(R"({"object_list": ["armchair_1"], "element_list": ["door_1"], "relationships": {"distance": [["armchair_1", "door_1", "adjacent"]]}})"),
      Catch::Contains("use arch_distance"));
  CHECK_THAT(err(R"({"object_list": ["armchair_1"], "element_list": ["gate_1"]})"),
             Catch::Contains("expected an element id"));
  CHECK_THAT(err("{\"object_list\": [\"armchair_1\",\n ]}"),
             Catch::Contains("g.json:2:") && Catch::Contains("malformed JSON"));
}

TEST_CASE("graph json: warnings for edges the sparse rule does not produce", "[relation]") {
  const std::string text = R"({
    "object_list": ["multi_seat_sofa_1", "dining_chair_1", "pendant_lamp_1", "dining_table_1"],
    "relationships": {
      "direction": [["dining_chair_1", "multi_seat_sofa_1", "front"], ["pendant_lamp_1", "dining_table_1", "above"]],
      "alignment": [["pendant_lamp_1", "dining_table_1", "x-align"]],
      "distance": [["dining_chair_1", "dining_table_1", "adjacent"], ["dining_chair_1", "dining_table_1", "adjacent"]],
      "symmetry": [["dining_chair_1", "dining_table_1", "none"]]
    }})";
  const GraphJsonResult r = parse(text);
  REQUIRE(r.warnings.size() == 4);
  CHECK_THAT(r.warnings[0], Catch::Contains("/relationships/direction/0") &&
                                Catch::Contains("not in a common zone"));
  CHECK_THAT(r.warnings[1],
             Catch::Contains("/relationships/direction/1") && Catch::Contains("alignment only"));
  CHECK_THAT(r.warnings[2], Catch::Contains("/relationships/distance/1: repeats"));
  CHECK_THAT(r.warnings[3], Catch::Contains("means no relation"));
  CHECK(r.graph.edges.size() == 4);  // warned edges are kept, repeats and "none" are not
}

TEST_CASE("records: 3D-Front-Relationship files round-trip and reject bad records", "[relation]") {
  RelationRecordsFile f;
  f.room_type = "livingroom";
  f.kind = GraphKind::Sparse;
  data::Room a = sample_room();
  data::Room b = rigid_motion(sample_room(), 0.5, 1, 1);
  b.uid = "second";
  b.split = "val";
  f.records.push_back({a.split, living().extract(a, GraphKind::Sparse)});
  f.records.push_back({b.split, living().extract(b, GraphKind::Sparse)});
  const std::string text = relation_records_to_json(f, living().config());
  const RelationRecordsFile back = parse_relation_records(text, "r.json", living().rules());
  CHECK(back.room_type == "livingroom");
  CHECK(back.kind == GraphKind::Sparse);
  REQUIRE(back.records.size() == 2);
  CHECK(back.records[0] == f.records[0]);
  CHECK(back.records[1] == f.records[1]);
  CHECK(relation_records_to_json(back, living().config()) == text);
  // One room per line.
  CHECK(std::count(text.begin(), text.end(), '\n') == 6);

  std::string bad = text;
  bad.replace(bad.find("\"front\""), 7, "\"ahead\"");
  CHECK_THROWS_WITH(
      parse_relation_records(bad, "r.json", living().rules()),
      Catch::Contains("r.json: /rooms/") && Catch::Contains("unknown direction value \"ahead\""));
}
