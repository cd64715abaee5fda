// Real 3D-FRONT rooms with walls, doors and windows (tests/fixtures/relation, taken
// from the raw house import): self-compliance, invariance, round trips, frame checks.
#include <catch2/catch.hpp>
#include <cstdio>
#include <map>
#include <tuple>

#include "data/room_loader.h"
#include "relation/compliance.h"
#include "relation/extract.h"
#include "relation/extract_checks.h"
#include "relation/graph_json.h"
#include "relation/graph_records.h"
#include "relation_test_util.h"

using namespace caslayout;
using namespace caslayout::relation;
using namespace caslayout::relation::test;

namespace {

std::vector<data::Room> fixture(const std::string& type) {
  return data::load_rooms(std::string(CASLAYOUT_SOURCE_DIR) + "/tests/fixtures/relation/" + type +
                          "_rooms.json");
}

// Edges by (subject object, reference kind, reference index, category) -> value.
std::map<std::tuple<int, int, int, int>, int> edge_map(const RelationGraph& g) {
  std::map<std::tuple<int, int, int, int>, int> m;
  for (const auto& e : g.edges) {
    const Node& a = g.nodes[size_t(e.subj)];
    const Node& b = g.nodes[size_t(e.ref)];
    m[{a.source, int(b.kind), b.source, int(e.cat)}] = e.sub;
  }
  return m;
}

}  // namespace

TEST_CASE("real rooms: doors and windows arrive, and every object gets its element edges",
          "[relation]") {
  for (const char* type : {"bedroom", "livingroom"}) {
    const RelationExtractor ex(config(type));
    for (const auto& r : fixture(type)) {
      INFO(r.uid);
      const RelationGraph g = ex.extract(r, GraphKind::Sparse);
      int doors_windows = 0;
      for (const auto& nd : g.nodes)
        doors_windows += nd.kind == NodeKind::Door || nd.kind == NodeKind::Window;
      CHECK(doors_windows > 0);
      long arch = 0;
      for (const auto& e : g.edges) arch += e.cat == Category::ArchDistance;
      CHECK(arch == long(r.objects.size()) * (1 + doors_windows));
    }
  }
}

TEST_CASE("real rooms: self-compliance is 100% for sparse and dense graphs", "[relation]") {
  for (const char* type : {"bedroom", "livingroom"}) {
    const RelationExtractor ex(config(type));
    for (const auto& r : fixture(type))
      for (GraphKind kind : {GraphKind::Sparse, GraphKind::Dense}) {
        const ComplianceReport rep = score_compliance(ex.extract(r, kind), r, ex);
        INFO(r.uid << " " << graph_kind_name(kind));
        CHECK(rep.overall().total > 0);
        CHECK(rep.overall().satisfied == rep.overall().total);
      }
  }
}

TEST_CASE("real rooms: relations are unchanged by turning and moving the room", "[relation]") {
  const RelationExtractor ex(config("livingroom"));
  for (const auto& r : fixture("livingroom")) {
    const auto m0 = edge_map(ex.extract(r, GraphKind::Sparse));
    for (double angle : {kPi / 2, 0.61, -2.2}) {
      INFO(r.uid << " angle " << angle);
      const auto m1 = edge_map(ex.extract(rigid_motion(r, angle, 1.3, -0.4), GraphKind::Sparse));
      long same = 0, swapped = 0;
      for (const auto& kv : m0) {
        auto it = m1.find(kv.first);
        if (it == m1.end()) {
          // Only an indistinguishable pair may swap subject and reference.
          const auto& [s, kind, ref, cat] = kv.first;
          REQUIRE(kind == int(NodeKind::Furniture));
          REQUIRE(r.objects[size_t(s)].label == r.objects[size_t(ref)].label);
          it = m1.find({ref, kind, s, cat});
          REQUIRE(it != m1.end());
          ++swapped;
        }
        CHECK(it->second == kv.second);
        ++same;
      }
      CHECK(m1.size() == m0.size());
      CHECK(swapped <= same / 10);
    }
  }
}

TEST_CASE("real rooms: graph JSON and record files round-trip exactly, through files",
          "[relation]") {
  const RelationExtractor ex(config("livingroom"));
  const auto rooms = fixture("livingroom");
  RelationRecordsFile f;
  f.room_type = "livingroom";
  f.kind = GraphKind::Dense;
  const std::string dir = std::string(CASLAYOUT_BINARY_DIR) + "/";
  for (const auto& r : rooms) {
    const RelationGraph g = ex.extract(r, GraphKind::Sparse);
    const std::string path = dir + "test_relation_graph.json";
    write_graph_json(path, g);
    const GraphJsonResult back = read_graph_json(path, ex.rules());
    CHECK(back.warnings.empty());
    CHECK(back.graph == g);
    f.records.push_back({r.split, ex.extract(r, GraphKind::Dense)});
    std::remove(path.c_str());
  }
  const std::string path = dir + "test_relation_records.json";
  write_relation_records(path, f, ex.config());
  const RelationRecordsFile back = read_relation_records(path, ex.rules());
  REQUIRE(back.records.size() == f.records.size());
  for (size_t i = 0; i < f.records.size(); ++i) CHECK(back.records[i] == f.records[i]);
  std::remove(path.c_str());
}

TEST_CASE("real rooms: the front-axis checks hold", "[relation]") {
  FrameChecks c;
  for (const char* type : {"bedroom", "livingroom"})
    for (const auto& r : fixture(type)) c.add(frame_checks(r));
  REQUIRE(c.nightstands_left + c.nightstands_right >= 4);
  CHECK(c.nightstands_left == c.nightstands_right);
  REQUIRE(c.chair_table_pairs >= 4);
  CHECK(c.facing_rate() > 0.9);
}
