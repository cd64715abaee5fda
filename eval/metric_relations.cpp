#include "eval/metric_relations.h"

#include "core/error.h"

namespace caslayout::eval {

ComplianceTally relation_compliance(const std::vector<data::Room>& rooms,
                                    const std::vector<const relation::RelationGraph*>& graphs,
                                    const relation::RelationExtractor& extractor) {
  CL_CHECK(rooms.size() == graphs.size(), "relation_compliance: ", rooms.size(), " rooms, ", graphs.size(), " graphs");
  ComplianceTally t;
  for (size_t i = 0; i < rooms.size(); ++i) {
    if (!graphs[i]) {
      ++t.rooms_without_graph;
      continue;
    }
    t.report.add(relation::score_compliance(*graphs[i], rooms[i], extractor));
    ++t.rooms;
  }
  return t;
}

ComplianceTally self_compliance(const std::vector<data::Room>& rooms, const relation::RelationExtractor& extractor,
                                relation::GraphKind kind) {
  ComplianceTally t;
  for (const auto& r : rooms) {
    relation::RelationGraph g = extractor.extract(r, kind);
    t.report.add(relation::score_compliance(g, r, extractor));
    ++t.rooms;
  }
  return t;
}

}  // namespace caslayout::eval
