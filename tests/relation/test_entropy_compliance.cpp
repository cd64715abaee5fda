// Entropy of relation distributions (docs/design/relations.md §7) and compliance scoring (§8).
#include <catch2/catch.hpp>

#include "core/error.h"
#include "relation/compliance.h"
#include "relation/entropy.h"
#include "relation_test_util.h"

using namespace caslayout;
using namespace caslayout::relation;
using namespace caslayout::relation::test;

namespace {

const RelationExtractor& living() {
  static const RelationExtractor ex(config("livingroom"));
  return ex;
}

data::Room scene(double jitter) {
  data::Room r = room("livingroom",
                      {obj("dining_table", 0, 0, 0.8, 0.45, 0, 0, 0.375, "t"),
                       obj("dining_chair", -0.35 + jitter, 0.76, 0.22, 0.25, kPi, 0, 0.45, "c"),
                       obj("dining_chair", 0.35, 0.76 + jitter, 0.22, 0.25, kPi, 0, 0.45, "c"),
                       obj("dining_chair", 0, -0.76, 0.22, 0.25, 0, 0, 0.45, "c"),
                       obj("pendant_lamp", 0, 0, 0.3, 0.3, 0, 2.2, 0.2),
                       obj("multi_seat_sofa", -2.5, 1.0, 1.0, 0.45, kPi / 2),
                       obj("coffee_table", -1.4, 1.0, 0.5, 0.3, kPi / 2)},
                      3.5, 2.6);
  r.elements.push_back(element(data::ElementKind::Door, -3.5, -1.5, 0.45, kPi / 2));
  return r;
}

}  // namespace

TEST_CASE("entropy: histogram entropy in bits", "[relation]") {
  CHECK(histogram_entropy_bits({}) == 0.0);
  CHECK(histogram_entropy_bits({0, 5}) == 0.0);
  CHECK(histogram_entropy_bits({0, 3, 3}) == Approx(1.0));
  CHECK(histogram_entropy_bits({0, 1, 1, 1, 1}) == Approx(2.0));
  CHECK(histogram_entropy_bits({7, 1, 1}, 1) == Approx(1.0));  // first = 1 skips the None bin
}

TEST_CASE("entropy: the paper's mean over class pairs and the weighted variant", "[relation]") {
  // Two class pairs: (chair, table) always "front" -> 0 bits; (armchair, sofa) half
  // left, half right -> 1 bit. Mean = 0.5; weighted by counts (3 vs 1... here 2 vs 2).
  auto graph = [](std::vector<std::pair<std::string, std::string>> nodes,
                  std::vector<RelationEdge> edges) {
    RelationGraph g;
    for (size_t i = 0; i < nodes.size(); ++i)
      g.nodes.push_back(Node{nodes[i].first, nodes[i].second, NodeKind::Furniture, int(i)});
    g.edges = std::move(edges);
    for (const auto& e : g.edges) g.pairs.push_back({e.subj, e.ref, category_bit(e.cat)});
    return g;
  };
  RelationStats st(config("livingroom").classes);
  for (int k = 0; k < 3; ++k)
    st.add(graph({{"dining_chair_1", "dining_chair"}, {"dining_table_1", "dining_table"}},
                 {{0, 1, Category::Direction, int(Direction::Front)}}));
  st.add(graph({{"armchair_1", "armchair"}, {"multi_seat_sofa_1", "multi_seat_sofa"}},
               {{0, 1, Category::Direction, int(Direction::Left)}}));
  st.add(graph({{"armchair_1", "armchair"}, {"multi_seat_sofa_1", "multi_seat_sofa"}},
               {{0, 1, Category::Direction, int(Direction::Right)}}));
  const EntropyResult h = st.entropy(ReportRow::Direction, false);
  CHECK(h.class_pairs == 2);
  CHECK(h.samples == 5);
  CHECK(h.mean_bits == Approx(0.5));
  CHECK(h.weighted_bits == Approx(2.0 / 5.0));
  CHECK(st.value_counts(ReportRow::Direction)[size_t(Direction::Front)] == 3);
}

TEST_CASE("entropy: None counts for alignment only where the pair is kept", "[relation]") {
  RelationStats st(config("livingroom").classes);
  for (double j : {0.0, 0.03, 0.2}) st.add(living().extract(scene(j), GraphKind::Sparse));
  const EntropyResult with_none = st.entropy(ReportRow::Alignment, true);
  const EntropyResult without = st.entropy(ReportRow::Alignment, false);
  CHECK(with_none.samples > without.samples);
  CHECK(st.value_counts(ReportRow::Alignment)[0] == with_none.samples - without.samples);
  // Kept pairs always carry a direction and a distance: no None there.
  CHECK(st.value_counts(ReportRow::Direction)[0] == 0);
  CHECK(st.value_counts(ReportRow::WallDistance)[0] == 0);
  CHECK(st.entropy(ReportRow::DoorWindowDistance, false).samples == 3 * 7);
}

TEST_CASE("compliance: a layout scored against its own graph is 100% compliant", "[relation]") {
  for (GraphKind kind : {GraphKind::Sparse, GraphKind::Dense})
    for (double j : {0.0, 0.07}) {
      const data::Room r = scene(j);
      const RelationGraph g = living().extract(r, kind);
      const ComplianceReport rep = score_compliance(g, r, living());
      for (int k = 0; k < kNumReportRows; ++k) {
        INFO(report_row_name(ReportRow(k)));
        CHECK(rep.rows[size_t(k)].satisfied == rep.rows[size_t(k)].total);
      }
      CHECK(rep[ReportRow::Direction].total > 0);
      CHECK(rep[ReportRow::WallDistance].total == 7);
      CHECK(rep[ReportRow::DoorWindowDistance].total == 7);
      CHECK(rep.overall().rate() == 1.0);
      // The same layout turned and moved is still fully compliant.
      CHECK(score_compliance(g, rigid_motion(r, 1.1, 2, -1), living()).overall().rate() == 1.0);
    }
}

TEST_CASE("compliance: moved objects break exactly the relations they change", "[relation]") {
  const data::Room r = scene(0);
  const RelationGraph g = living().extract(r, GraphKind::Sparse);
  data::Room moved = r;
  // The third chair (behind the table, attached) moves 1 m further back: its
  // distance to the table and its alignment with the others change, its direction not.
  moved.objects[3].obb.cy -= 1.0;
  const ComplianceReport rep = score_compliance(g, moved, living());
  CHECK(rep[ReportRow::Direction].satisfied == rep[ReportRow::Direction].total);
  CHECK(rep[ReportRow::Distance].satisfied < rep[ReportRow::Distance].total);
  CHECK(rep.overall().rate() < 1.0);
  CHECK(rep.overall().rate() > 0.5);
  // Turning the table by 90 degrees changes the chairs' directions.
  data::Room turned = r;
  turned.objects[0].obb.theta = kPi / 2;
  CHECK(score_compliance(g, turned, living())[ReportRow::Direction].rate() < 1.0);
}

TEST_CASE("compliance: a graph that does not match the layout is an input error", "[relation]") {
  const data::Room r = scene(0);
  const RelationGraph g = living().extract(r, GraphKind::Sparse);
  data::Room fewer = r;
  fewer.objects.pop_back();
  CHECK_THROWS_WITH(score_compliance(g, fewer, living()),
                    Catch::Contains("node coffee_table_1") && Catch::Contains("6 objects"));
  data::Room other = r;
  other.objects[1].label = "armchair";
  CHECK_THROWS_WITH(score_compliance(g, other, living()),
                    Catch::Contains("expected a dining_chair at object 1, found a armchair"));
  data::Room no_door = r;
  no_door.elements.clear();
  CHECK_THROWS_WITH(score_compliance(g, no_door, living()), Catch::Contains("node door_1"));
}
