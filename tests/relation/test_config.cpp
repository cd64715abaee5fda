// Relation configs: the shipped files load, thresholds default to docs/design/relations.md,
// and mistakes are reported with the file and JSON pointer.
#include <catch2/catch.hpp>

#include "core/error.h"
#include "relation/relation_config.h"
#include "relation/relations.h"
#include "relation/sparse.h"
#include "relation_test_util.h"

using namespace caslayout;
using namespace caslayout::relation;

namespace {
std::string minimal(const std::string& extra) {
  return R"({"format": "caslayout-relations-config", "version": 1, "room_type": "test", )" + extra +
         R"("classes": ["a", "b", "lamp"],
    "zones": {"lists": [{"name": "z", "role": "primary", "classes": ["a", "b"], "anchors": ["a"]},
                        {"name": "light", "role": "lighting", "classes": ["lamp"]}]}})";
}
std::string error_of(const std::string& text) {
  try {
    parse_relation_config(text, "c.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST_CASE("config: the shipped room-type configs load with the docs/design/relations.md values", "[relation]") {
  for (const char* type : {"bedroom", "livingroom", "diningroom"}) {
    const RelationConfig c = test::config(type);
    CHECK(c.room_type == type);
    CHECK(c.direction.ray_angle_deg == 30);
    CHECK(c.distance.attach_m == 0.2);
    CHECK(c.distance.adjacent_m == 1.5);
    CHECK(c.align.center_tol_m == 0.10);
    CHECK(c.align.edge_tol_m == 0.05);
    CHECK(c.symmetry.mirror_tol_deg == 10);
    CHECK(c.zones.anchor_link_m == 1.5);
    CHECK(c.classes.size() == (std::string(type) == "bedroom" ? 21u : 24u));
    // Round trip through the echo form.
    const RelationConfig back = parse_relation_config(relation_config_to_json(c), "echo");
    CHECK(relation_config_to_json(back) == relation_config_to_json(c));
  }
  // The transitional (anchor) set of the living-room prompts.
  const ZoneRules rules(test::config("livingroom"));
  std::vector<std::string> anchors;
  for (int c = 0; c < rules.num_classes(); ++c)
    if (rules.is_anchor(c)) anchors.push_back(rules.class_name(c));
  CHECK(anchors == std::vector<std::string>{"coffee_table", "console_table", "corner_side_table",
                                            "desk", "dining_table", "round_end_table"});
}

TEST_CASE("config: defaults apply to omitted keys; unknown keys and bad values are located",
          "[relation]") {
  const RelationConfig c =
      parse_relation_config(minimal(R"("align": {"center_tol_m": 0.05}, )"), "c.json");
  CHECK(c.align.center_tol_m == 0.05);
  CHECK(c.align.edge_tol_m == 0.05);
  CHECK(c.distance.adjacent_m == 1.5);
  CHECK_THAT(error_of(minimal(R"("align": {"centre_tol_m": 0.05}, )")),
             Catch::Contains("c.json: /align/centre_tol_m: unknown key"));
  CHECK_THAT(error_of(minimal(R"("distance": {"attach_m": 2.0}, )")),
             Catch::Contains("/distance/adjacent_m: expected adjacent_m > attach_m"));
  CHECK_THAT(error_of(minimal(R"("direction": {"ray_angle_deg": "30"}, )")),
             Catch::Contains("/direction/ray_angle_deg: expected a number, found a string"));
  CHECK_THAT(error_of(minimal(R"("edges": {"direction_rule": "bigger"}, )")),
             Catch::Contains("/edges/direction_rule"));
  CHECK_THAT(error_of(minimal(R"("colour": 1, )")), Catch::Contains("/colour: unknown key"));
  CHECK_THAT(error_of(R"({"format": "caslayout-relations-config", "version": 2})"),
             Catch::Contains("/version: expected 1, found 2"));
  // Zone lists must name vocabulary classes and cover every class.
  std::string t = minimal("");
  CHECK_THAT(error_of(t.replace(t.find("[\"a\", \"b\"]"), 10, "[\"a\", \"c\"]")),
             Catch::Contains("/zones/lists/0/classes/1: \"c\" is not in"));
  t = minimal("");
  CHECK_THAT(error_of(t.replace(t.find("[\"a\", \"b\"]"), 10, "[\"a\"]")),
             Catch::Contains("class \"b\" is in no zone list"));
  t = minimal("");
  CHECK_THAT(error_of(t.replace(t.find("\"anchors\": [\"a\"]"), 16, "\"anchors\": [\"lamp\"]")),
             Catch::Contains(
                 "/zones/lists/0/anchors/0: anchor \"lamp\" is not one of this zone's classes"));
  CHECK_THAT(error_of("{\"format\": 1"),
             Catch::Contains("c.json:1:") && Catch::Contains("malformed JSON"));
  CHECK_THROWS_WITH(load_relation_config("/nonexistent/x.json"),
                    Catch::Contains("/nonexistent/x.json: cannot open"));
}

TEST_CASE("vocabulary: names, spellings and the 16-d one-hot layout", "[relation]") {
  int total = 0;
  std::vector<bool> used(kNumSubcategories, false);
  for (Category c : all_categories()) {
    Category back;
    REQUIRE(parse_category(category_name(c), &back));
    CHECK(back == c);
    for (int v = 1; v <= num_values(c); ++v) {
      CHECK(parse_value(c, value_name(c, v)) == v);
      CHECK(parse_value(c, prompt_value_name(c, v)) == v);
      const int k = subcategory_index(c, v);
      REQUIRE(k >= 0);
      REQUIRE(k < kNumSubcategories);
      CHECK_FALSE(used[size_t(k)]);
      used[size_t(k)] = true;
      ++total;
    }
  }
  CHECK(total == kNumSubcategories);
  CHECK(parse_value(Category::Distance, "Attach  To") == int(Distance::Attach));
  CHECK(parse_value(Category::Alignment, "x-center-align") == int(Alignment::XCenter));
  CHECK(parse_value(Category::Direction, "none") == 0);
  CHECK(parse_value(Category::Direction, "north") == 0);
}
