#pragma once
// Relation statistics and the entropy check of docs/design/relations.md §7:
//   H = -(1/n) sum_i sum_j p(x_ij) log2 p(x_ij),
// i over the n ordered class pairs (class of A, class of B) seen in the graphs, j
// over the values of the category, p(x_ij) the frequency of value j within pair i.
// For wall and door/window distance the pair is (class of A, element kind).
#include <array>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "relation/relations.h"

namespace caslayout::relation {

struct EntropyResult {
  double mean_bits = 0;      // the paper's H: every class pair weighs the same
  double weighted_bits = 0;  // pairs weighted by their counts, i.e. H(value | class pair)
  long class_pairs = 0;      // n
  long samples = 0;          // relations counted
};

class RelationStats {
 public:
  explicit RelationStats(std::vector<std::string> classes);

  // Counts a graph's kept pairs (graph.pairs) and edges. A pair kept for alignment
  // or symmetry whose value is None counts as None; graphs without `pairs` (read
  // back from edges) contribute their edges only.
  void add(const RelationGraph& g);

  // include_none: count None as one more value (alignment and symmetry only: kept
  // pairs always have a direction and a distance).
  // min_count: leave out class pairs seen fewer times (rare pairs have a near-zero
  // entropy that says little; the paper does not say whether it drops them).
  EntropyResult entropy(ReportRow row, bool include_none, long min_count = 1) const;
  // Total count of each value of the row's category; index 0 is None.
  std::vector<long> value_counts(ReportRow row) const;
  long graphs() const { return graphs_; }

 private:
  int class_of(const RelationGraph& g, int node) const;
  std::vector<std::string> classes_;
  std::map<std::string, int> index_;
  // Per row: (class of A, class of B or -1 wall / -2 door / -3 window) -> value counts.
  std::array<std::map<std::pair<int, int>, std::vector<long>>, kNumReportRows> counts_;
  long graphs_ = 0;
};

// Entropy in bits of a histogram (zeros ignored); 0 for an empty one.
double histogram_entropy_bits(const std::vector<long>& counts, size_t first = 0);

}  // namespace caslayout::relation
