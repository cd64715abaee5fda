#pragma once
// Relation compliance over a set of layouts (docs/design/metrics.md §9, docs/design/relations.md §8):
// each layout is scored against its input graph with the relation extractor, and
// the per-category counts are pooled over the set (so a category's rate is the
// fraction of all its input edges that the layouts reproduce).
#include <vector>

#include "data/layout.h"
#include "relation/compliance.h"
#include "relation/extract.h"
#include "relation/sparse.h"

namespace caslayout::eval {

struct ComplianceTally {
  relation::ComplianceReport report;
  long rooms = 0;                // layouts scored
  long rooms_without_graph = 0;  // layouts with a null graph, skipped
};

// graphs[i] is the input graph of rooms[i] (nullptr = none; skipped). Errors of
// score_compliance (a node that does not match the layout) propagate.
ComplianceTally relation_compliance(const std::vector<data::Room>& rooms,
                                    const std::vector<const relation::RelationGraph*>& graphs,
                                    const relation::RelationExtractor& extractor);

// Each room against the graph extracted from itself: the extractor's
// self-consistency (100 % unless extraction and scoring disagree). This is what a
// real set "scores"; generated sets need their input graphs.
ComplianceTally self_compliance(const std::vector<data::Room>& rooms, const relation::RelationExtractor& extractor,
                                relation::GraphKind kind = relation::GraphKind::Sparse);

}  // namespace caslayout::eval
