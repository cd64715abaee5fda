#include "relation/relations.h"

#include <algorithm>
#include <cctype>

#include "core/error.h"

namespace caslayout::relation {

namespace {

struct ValueSpelling {
  const char* canonical;
  const char* prompt;
  // Further accepted spellings after normalisation (lower case, '_' for '-' and ' ').
  std::vector<const char*> aliases;
};

const std::vector<ValueSpelling>& spellings(Category c) {
  static const std::vector<ValueSpelling> direction = {
      {"left", "left", {"left_of"}},
      {"right", "right", {"right_of"}},
      {"front", "front", {"in_front_of", "in_front"}},
      {"behind", "behind", {"back"}},
      {"under", "under", {"below"}},
      {"above", "above", {"over", "on_top_of"}}};
  static const std::vector<ValueSpelling> distance = {
      {"attach", "attach to", {"attach_to", "attached", "attached_to"}},
      {"adjacent", "adjacent", {"adjacent_to"}},
      {"distant", "distant", {"distant_from"}}};
  static const std::vector<ValueSpelling> alignment = {
      {"edge", "edge-align", {"edge_align", "edge_aligned"}},
      {"x_center", "x-align", {"x_align", "x_center_align", "x_centre", "x_centre_align"}},
      {"y_center", "y-align", {"y_align", "y_center_align", "y_centre", "y_centre_align"}}};
  static const std::vector<ValueSpelling> symmetry = {{"symmetric", "yes", {"true"}}};
  switch (c) {
    case Category::Direction:
      return direction;
    case Category::Distance:
    case Category::ArchDistance:
      return distance;
    case Category::Alignment:
      return alignment;
    case Category::Symmetry:
      return symmetry;
  }
  CL_CHECK(false, "unknown category ", int(c));
  return direction;
}

std::string normalise(const std::string& s) {
  std::string out;
  for (char ch : s) {
    unsigned char u = static_cast<unsigned char>(ch);
    if (ch == '-' || ch == ' ')
      out += '_';
    else
      out += char(std::tolower(u));
  }
  // Collapse repeated separators so "attach  to" still parses.
  out.erase(
      std::unique(out.begin(), out.end(), [](char a, char b) { return a == '_' && b == '_'; }),
      out.end());
  return out;
}

}  // namespace

const std::array<Category, kNumCategories>& all_categories() {
  static const std::array<Category, kNumCategories> cats = {Category::Direction, Category::Distance,
                                                            Category::Alignment, Category::Symmetry,
                                                            Category::ArchDistance};
  return cats;
}

const char* category_name(Category c) {
  switch (c) {
    case Category::Direction:
      return "direction";
    case Category::Distance:
      return "distance";
    case Category::Alignment:
      return "alignment";
    case Category::Symmetry:
      return "symmetry";
    case Category::ArchDistance:
      return "arch_distance";
  }
  return "?";
}

bool parse_category(const std::string& s, Category* out) {
  for (Category c : all_categories())
    if (s == category_name(c)) {
      *out = c;
      return true;
    }
  return false;
}

int num_values(Category c) { return int(spellings(c).size()); }

const char* value_name(Category c, int sub) {
  CL_CHECK(sub >= 1 && sub <= num_values(c), "value ", sub, " of ", category_name(c));
  return spellings(c)[size_t(sub - 1)].canonical;
}

const char* prompt_value_name(Category c, int sub) {
  CL_CHECK(sub >= 1 && sub <= num_values(c), "value ", sub, " of ", category_name(c));
  return spellings(c)[size_t(sub - 1)].prompt;
}

int parse_value(Category c, const std::string& s) {
  const std::string n = normalise(s);
  const auto& sp = spellings(c);
  for (size_t i = 0; i < sp.size(); ++i) {
    if (n == normalise(sp[i].canonical) || n == normalise(sp[i].prompt)) return int(i) + 1;
    for (const char* a : sp[i].aliases)
      if (n == a) return int(i) + 1;
  }
  return 0;
}

int subcategory_index(Category c, int sub) {
  CL_CHECK(sub >= 1 && sub <= num_values(c), "value ", sub, " of ", category_name(c));
  int offset = 0;
  for (Category k : all_categories()) {
    if (k == c) break;
    offset += num_values(k);
  }
  return offset + sub - 1;
}

bool category_joins(Category c, NodeKind subj, NodeKind ref) {
  if (subj != NodeKind::Furniture) return false;
  return c == Category::ArchDistance ? ref != NodeKind::Furniture : ref == NodeKind::Furniture;
}

const char* node_kind_name(NodeKind k) {
  switch (k) {
    case NodeKind::Furniture:
      return "furniture";
    case NodeKind::Wall:
      return "wall";
    case NodeKind::Door:
      return "door";
    case NodeKind::Window:
      return "window";
  }
  return "?";
}

int RelationGraph::num_furniture() const {
  int n = 0;
  for (const auto& nd : nodes) n += nd.kind == NodeKind::Furniture;
  return n;
}

int RelationGraph::find(const std::string& id) const {
  for (size_t i = 0; i < nodes.size(); ++i)
    if (nodes[i].id == id) return int(i);
  return -1;
}

int RelationGraph::value(int subj, int ref, Category cat) const {
  for (const auto& e : edges)
    if (e.subj == subj && e.ref == ref && e.cat == cat) return e.sub;
  return 0;
}

void RelationGraph::sort_edges() {
  std::sort(edges.begin(), edges.end(), [](const RelationEdge& a, const RelationEdge& b) {
    if (a.cat != b.cat) return a.cat < b.cat;
    if (a.subj != b.subj) return a.subj < b.subj;
    if (a.ref != b.ref) return a.ref < b.ref;
    return a.sub < b.sub;
  });
}

const char* report_row_name(ReportRow r) {
  switch (r) {
    case ReportRow::Direction:
      return "direction";
    case ReportRow::Distance:
      return "distance";
    case ReportRow::Alignment:
      return "alignment";
    case ReportRow::Symmetry:
      return "symmetry";
    case ReportRow::WallDistance:
      return "wall_distance";
    case ReportRow::DoorWindowDistance:
      return "door_window_distance";
  }
  return "?";
}

ReportRow report_row(const RelationGraph& g, const RelationEdge& e) {
  switch (e.cat) {
    case Category::Direction:
      return ReportRow::Direction;
    case Category::Distance:
      return ReportRow::Distance;
    case Category::Alignment:
      return ReportRow::Alignment;
    case Category::Symmetry:
      return ReportRow::Symmetry;
    case Category::ArchDistance:
      break;
  }
  CL_CHECK(e.ref >= 0 && size_t(e.ref) < g.nodes.size(), "edge reference ", e.ref);
  return g.nodes[size_t(e.ref)].kind == NodeKind::Wall ? ReportRow::WallDistance
                                                       : ReportRow::DoorWindowDistance;
}

Category report_row_category(ReportRow r) {
  switch (r) {
    case ReportRow::Direction:
      return Category::Direction;
    case ReportRow::Distance:
      return Category::Distance;
    case ReportRow::Alignment:
      return Category::Alignment;
    case ReportRow::Symmetry:
      return Category::Symmetry;
    case ReportRow::WallDistance:
    case ReportRow::DoorWindowDistance:
      return Category::ArchDistance;
  }
  return Category::Direction;
}

std::vector<uint8_t> dense_furniture_relations(const RelationGraph& g, int n) {
  CL_CHECK(n >= g.num_furniture(), "dense view of ", g.num_furniture(), " furniture nodes into ", n,
           " slots");
  std::vector<uint8_t> out(size_t(n) * size_t(n) * kNumCategories, 0);
  for (const auto& e : g.edges) {
    if (e.cat == Category::ArchDistance) continue;
    CL_CHECK(g.nodes[size_t(e.subj)].kind == NodeKind::Furniture &&
                 g.nodes[size_t(e.ref)].kind == NodeKind::Furniture,
             "furniture edge between non-furniture nodes");
    out[(size_t(e.subj) * size_t(n) + size_t(e.ref)) * kNumCategories + size_t(e.cat)] =
        uint8_t(e.sub);
  }
  return out;
}

}  // namespace caslayout::relation
