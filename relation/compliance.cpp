#include "relation/compliance.h"

#include "core/error.h"

namespace caslayout::relation {

RowCount ComplianceReport::overall() const {
  RowCount t;
  for (const auto& r : rows) t.total += r.total, t.satisfied += r.satisfied;
  return t;
}

void ComplianceReport::add(const ComplianceReport& o) {
  got.clear();
  for (size_t k = 0; k < rows.size(); ++k) {
    rows[k].total += o.rows[k].total;
    rows[k].satisfied += o.rows[k].satisfied;
  }
}

namespace {
[[noreturn]] void mismatch(const data::Room& layout, const Node& nd, const std::string& what) {
  throw InputError(SourceLoc{"", 0, 0, "node " + nd.id},
                   "does not match layout \"" + layout.uid + "\": " + what);
}
}  // namespace

ComplianceReport score_compliance(const RelationGraph& g, const data::Room& layout,
                                  const RelationExtractor& extractor) {
  const RoomGeometry geo = RoomGeometry::build(layout, extractor.rules());
  for (const auto& nd : g.nodes) {
    if (nd.kind == NodeKind::Furniture) {
      if (nd.source < 0 || size_t(nd.source) >= layout.objects.size())
        mismatch(layout, nd,
                 "it stands for object " + std::to_string(nd.source) + " but the layout has " +
                     std::to_string(layout.objects.size()) + " objects");
      if (layout.objects[size_t(nd.source)].label != nd.label)
        mismatch(layout, nd,
                 "expected a " + nd.label + " at object " + std::to_string(nd.source) +
                     ", found a " + layout.objects[size_t(nd.source)].label);
    } else {
      const size_t have = geo.elements(nd.kind).size();
      if (nd.source < 0 || size_t(nd.source) >= have)
        mismatch(layout, nd,
                 std::string("the layout has ") + std::to_string(have) + " " +
                     node_kind_name(nd.kind) + " elements");
    }
  }
  const RelationConfig& cfg = extractor.config();
  ComplianceReport rep;
  rep.got.reserve(g.edges.size());
  for (const auto& e : g.edges) {
    const Node& a = g.nodes[size_t(e.subj)];
    const Node& b = g.nodes[size_t(e.ref)];
    CL_CHECK(a.kind == NodeKind::Furniture, "edge subject ", a.id, " is not furniture");
    const Box& ba = geo.objects[size_t(a.source)];
    int got = 0;
    if (e.cat == Category::ArchDistance) {
      double d;
      if (b.kind == NodeKind::Wall) {
        int w;
        d = geo.nearest_wall(ba, &w);
      } else {
        d = footprint_distance(ba, geo.elements(b.kind)[size_t(b.source)]);
      }
      got = int(distance_label(d, cfg.arch_distance.attach_m, cfg.arch_distance.adjacent_m));
    } else {
      CL_CHECK(b.kind == NodeKind::Furniture, "furniture edge to ", b.id);
      got = furniture_value(layout.objects[size_t(a.source)], ba, layout.objects[size_t(b.source)],
                            geo.objects[size_t(b.source)], e.cat, cfg);
    }
    rep.got.push_back(got);
    RowCount& row = rep[report_row(g, e)];
    ++row.total;
    if (got == e.sub) ++row.satisfied;
  }
  return rep;
}

}  // namespace caslayout::relation
