#include "relation/entropy.h"

#include <cmath>

#include "core/error.h"

namespace caslayout::relation {

// add() maps the four furniture categories onto the rows of the same number.
static_assert(int(ReportRow::Direction) == int(Category::Direction) &&
                  int(ReportRow::Distance) == int(Category::Distance) &&
                  int(ReportRow::Alignment) == int(Category::Alignment) &&
                  int(ReportRow::Symmetry) == int(Category::Symmetry),
              "furniture rows and categories share their numbering");

double histogram_entropy_bits(const std::vector<long>& counts, size_t first) {
  long total = 0;
  for (size_t k = first; k < counts.size(); ++k) total += counts[k];
  if (total == 0) return 0.0;
  double h = 0;
  for (size_t k = first; k < counts.size(); ++k) {
    if (counts[k] == 0) continue;
    const double p = double(counts[k]) / double(total);
    h -= p * std::log2(p);
  }
  return h;
}

RelationStats::RelationStats(std::vector<std::string> classes) : classes_(std::move(classes)) {
  for (size_t i = 0; i < classes_.size(); ++i) index_[classes_[i]] = int(i);
}

int RelationStats::class_of(const RelationGraph& g, int node) const {
  const Node& nd = g.nodes[size_t(node)];
  switch (nd.kind) {
    case NodeKind::Wall:
      return -1;
    case NodeKind::Door:
      return -2;
    case NodeKind::Window:
      return -3;
    case NodeKind::Furniture:
      break;
  }
  auto it = index_.find(nd.label);
  if (it == index_.end())
    throw InputError(SourceLoc{"", 0, 0, "room " + g.room_uid + ": node " + nd.id},
                     "class \"" + nd.label + "\" is not in the statistics vocabulary");
  return it->second;
}

void RelationStats::add(const RelationGraph& g) {
  ++graphs_;
  const size_t n = g.nodes.size();
  auto bump = [&](ReportRow row, int a, int b, int value) {
    auto& v = counts_[size_t(row)][{class_of(g, a), class_of(g, b)}];
    if (v.empty()) v.assign(size_t(num_values(report_row_category(row))) + 1, 0);
    ++v[size_t(value)];
  };
  // Arch-distance edges are always kept, so their edges are the samples.
  for (const auto& e : g.edges)
    if (e.cat == Category::ArchDistance) bump(report_row(g, e), e.subj, e.ref, e.sub);
  if (g.pairs.empty()) {
    for (const auto& e : g.edges)
      if (e.cat != Category::ArchDistance) bump(report_row(g, e), e.subj, e.ref, e.sub);
    return;
  }
  std::vector<uint8_t> value(n * n * kNumCategories, 0);
  for (const auto& e : g.edges)
    value[(size_t(e.subj) * n + size_t(e.ref)) * kNumCategories + size_t(e.cat)] = uint8_t(e.sub);
  for (const auto& p : g.pairs)
    for (Category c :
         {Category::Direction, Category::Distance, Category::Alignment, Category::Symmetry}) {
      if (!(p.categories & category_bit(c))) continue;
      const int v = value[(size_t(p.subj) * n + size_t(p.ref)) * kNumCategories + size_t(c)];
      bump(ReportRow(int(c)), p.subj, p.ref, v);
    }
}

EntropyResult RelationStats::entropy(ReportRow row, bool include_none, long min_count) const {
  EntropyResult r;
  const size_t first = include_none ? 0 : 1;
  double sum = 0, wsum = 0;
  for (const auto& kv : counts_[size_t(row)]) {
    long total = 0;
    for (size_t k = first; k < kv.second.size(); ++k) total += kv.second[k];
    // A pair seen only with None has no value distribution.
    if (total == 0 || total < min_count) continue;
    const double h = histogram_entropy_bits(kv.second, first);
    ++r.class_pairs;
    r.samples += total;
    sum += h;
    wsum += h * double(total);
  }
  if (r.class_pairs) {
    r.mean_bits = sum / double(r.class_pairs);
    r.weighted_bits = wsum / double(r.samples);
  }
  return r;
}

std::vector<long> RelationStats::value_counts(ReportRow row) const {
  std::vector<long> out(size_t(num_values(report_row_category(row))) + 1, 0);
  for (const auto& kv : counts_[size_t(row)])
    for (size_t k = 0; k < kv.second.size(); ++k) out[k] += kv.second[k];
  return out;
}

}  // namespace caslayout::relation
