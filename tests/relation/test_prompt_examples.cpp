// The worked examples of configs/prompts/*.md: every answer block parses with
// relation/graph_json.h for its room type without a warning (so the examples
// obey the sparse group rules they teach), and the class and group blocks the
// templates paste into the prompt match the vocabularies and configs/relations.
#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>

#include "data/vocab.h"
#include "relation/graph_json.h"
#include "relation/sparse.h"
#include "relation_test_util.h"

using namespace caslayout;
using namespace caslayout::relation;

namespace {

std::string read_prompt(const std::string& name) {
  std::ifstream is(std::string(CASLAYOUT_SOURCE_DIR) + "/configs/prompts/" + name);
  REQUIRE(is.good());
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

// The fenced block (```lang ... ```) that starts after position `from`.
std::string fenced_after(const std::string& text, size_t from, const std::string& lang, size_t* end = nullptr) {
  size_t open = text.find("```" + lang + "\n", from);
  REQUIRE(open != std::string::npos);
  open += 4 + lang.size();
  size_t close = text.find("\n```", open);
  REQUIRE(close != std::string::npos);
  if (end) *end = close + 4;
  return text.substr(open, close - open);
}

struct Answer {
  std::string room_type, json;
};

// Every "<!-- answer: TYPE -->" marker and the ```json block after it.
std::vector<Answer> answers(const std::string& text) {
  std::vector<Answer> out;
  const std::string mark = "<!-- answer: ";
  for (size_t at = text.find(mark); at != std::string::npos; at = text.find(mark, at + 1)) {
    size_t e = text.find(" -->", at);
    REQUIRE(e != std::string::npos);
    out.push_back({text.substr(at + mark.size(), e - at - mark.size()), fenced_after(text, e, "json")});
  }
  return out;
}

std::vector<std::string> split_list(std::string s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s + ",") {
    if (c == ',' || c == '.') {
      size_t a = cur.find_first_not_of(" \n"), b = cur.find_last_not_of(" \n");
      if (a != std::string::npos) out.push_back(cur.substr(a, b - a + 1));
      cur.clear();
    } else {
      cur += c;
    }
  }
  return out;
}

}  // namespace

TEST_CASE("prompt examples: every answer parses for its room type with no warning", "[relation][prompts]") {
  int seen_bed = 0, seen_living = 0;
  for (const char* file : {"llm_graph.md", "vlm_graph.md"}) {
    const auto list = answers(read_prompt(file));
    CHECK(list.size() >= 2);
    for (size_t i = 0; i < list.size(); ++i) {
      const Answer& a = list[i];
      INFO(file << " answer " << i << " (" << a.room_type << ")");
      ZoneRules rules(test::config(a.room_type));
      GraphJsonResult r = parse_graph_json(a.json, std::string(file) + "#" + std::to_string(i), rules);
      for (const auto& w : r.warnings) INFO(w);
      CHECK(r.warnings.empty());
      CHECK(r.graph.num_furniture() >= 4);
      CHECK(r.graph.edges.size() >= 5);
      CHECK(r.graph.room_type == a.room_type);
      const int n_max = a.room_type == "bedroom" ? 12 : 21;
      CHECK(r.graph.num_furniture() <= n_max);
      seen_bed += a.room_type == "bedroom";
      seen_living += a.room_type == "livingroom";
    }
  }
  CHECK(seen_bed >= 2);
  CHECK(seen_living >= 2);
}

TEST_CASE("prompt blocks: classes and groups match the vocabularies and relation configs", "[relation][prompts]") {
  const std::string text = read_prompt("llm_graph.md");
  for (const char* type : {"bedroom", "livingroom"}) {
    INFO(type);
    const size_t sec = text.find(std::string("### ") + type);
    REQUIRE(sec != std::string::npos);
    size_t after_classes = 0;
    const auto classes = split_list(fenced_after(text, sec, "text", &after_classes));
    CHECK(classes == data::builtin_vocab(type).classes);
    // One "- name: classes. Anchors: a, b." line per zone list, in config order.
    std::istringstream groups(fenced_after(text, after_classes, "text"));
    const RelationConfig cfg = test::config(type);
    size_t z = 0;
    for (std::string line; std::getline(groups, line); ++z) {
      REQUIRE(z < cfg.zone_lists.size());
      const ZoneSpec& zs = cfg.zone_lists[z];
      const size_t colon = line.find(": "), anchors = line.find(" Anchors: ");
      REQUIRE(colon != std::string::npos);
      std::string members = line.substr(colon + 2, anchors == std::string::npos ? std::string::npos : anchors - colon - 2);
      CHECK(split_list(members) == zs.classes);
      std::vector<std::string> an;
      if (anchors != std::string::npos) an = split_list(line.substr(anchors + 10));
      CHECK(an == zs.anchors);
    }
    CHECK(z == cfg.zone_lists.size());
  }
}
