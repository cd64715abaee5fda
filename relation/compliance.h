#pragma once
// Compliance (docs/design/relations.md §8): for an input relation graph and a layout, the
// fraction of the graph's edges, per category, that the layout reproduces when its
// relations are measured with the same extractor.
#include <array>
#include <string>
#include <vector>

#include "data/layout.h"
#include "relation/extract.h"
#include "relation/relations.h"

namespace caslayout::relation {

struct RowCount {
  long total = 0;
  long satisfied = 0;
  double rate() const { return total ? double(satisfied) / double(total) : 1.0; }
};

struct ComplianceReport {
  std::array<RowCount, kNumReportRows> rows{};
  // The value the layout has, per edge of the graph in its order (0 = None); an
  // edge is met when got[k] == g.edges[k].sub. Empty after add().
  std::vector<int> got;
  RowCount& operator[](ReportRow r) { return rows[size_t(r)]; }
  const RowCount& operator[](ReportRow r) const { return rows[size_t(r)]; }
  RowCount overall() const;
  void add(const ComplianceReport& o);
};

// Scores `layout` against graph g. Furniture node i stands for layout.objects[source]
// and must carry the same class; element nodes stand for the source-th wall, door or
// window of the layout (walls from the floor polygon when it lists none). A wall edge
// is met when the layout's distance to its nearest wall has the edge's value (the
// paper's furniture-to-boundary distance); door and window edges use that element.
// Throws InputError when a node does not match the layout.
ComplianceReport score_compliance(const RelationGraph& g, const data::Room& layout,
                                  const RelationExtractor& extractor);

}  // namespace caslayout::relation
