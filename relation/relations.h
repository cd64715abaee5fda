#pragma once
// The relation vocabulary of CasLayout (docs/design/relations.md §2) and the plain graph types
// that hold one room's relations. No geometry and no I/O here: extraction lives in
// extract.h / sparse.h, JSON forms in graph_json.h / graph_records.h.
//
// A graph's nodes are the room's furniture (in the room's stored order, so node i is
// room.objects[i]) followed by its building elements (walls, doors, windows). Edges
// are directed subject -> reference (the reference B is the frame the relation is
// measured in), one edge per category whose value is not None.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace caslayout::relation {

enum class Category : uint8_t {
  Direction = 0,
  Distance = 1,
  Alignment = 2,
  Symmetry = 3,
  ArchDistance = 4
};
constexpr int kNumCategories = 5;
// 6 + 3 + 3 + 1 + 3: the width of the subcategory one-hot R^s of the paper.
constexpr int kNumSubcategories = 16;

// Subcategory codes inside a category; 0 is None in every category (never stored
// as an edge, but a prediction target of the relation VAE).
enum class Direction : uint8_t { None = 0, Left, Right, Front, Behind, Under, Above };
enum class Distance : uint8_t { None = 0, Attach, Adjacent, Distant };  // also ArchDistance
enum class Alignment : uint8_t { None = 0, Edge, XCenter, YCenter };
enum class Symmetry : uint8_t { None = 0, Symmetric };

const std::array<Category, kNumCategories>& all_categories();
// "direction", "distance", "alignment", "symmetry", "arch_distance".
const char* category_name(Category c);
// Parses a category name; returns false if unknown.
bool parse_category(const std::string& s, Category* out);
// Number of non-None values of the category (6, 3, 3, 1, 3).
int num_values(Category c);
// Canonical spelling of value `sub` (1..num_values) of c: "left", "attach", "edge",
// "x_center", "symmetric", ... (see docs/relations.md).
const char* value_name(Category c, int sub);
// Spelling used by the paper's LLM/VLM prompts: "attach to", "edge-align",
// "x-align", "y-align", "yes"; the canonical name for the others.
const char* prompt_value_name(Category c, int sub);
// Accepts the canonical and the prompt spellings (case-insensitive, '-', '_' and ' '
// interchangeable). Returns 0 if the text names no value of c ("none" included).
int parse_value(Category c, const std::string& s);
// Position of (c, sub) in the 16-d subcategory one-hot; sub must be 1..num_values(c).
int subcategory_index(Category c, int sub);

enum class NodeKind : uint8_t { Furniture, Wall, Door, Window };
const char* node_kind_name(NodeKind k);  // "furniture", "wall", "door", "window"
// Whether category c can join a subject of kind `subj` to a reference of kind
// `ref`: furniture -> furniture for direction, distance, alignment and symmetry;
// furniture -> wall, door or window for arch distance.
bool category_joins(Category c, NodeKind subj, NodeKind ref);

struct Node {
  std::string id;     // stable id: "<label>_<k>" for furniture, "wall_<k>", "door_<k>", ...
  std::string label;  // class name for furniture; "wall", "door", "window" for elements
  NodeKind kind = NodeKind::Furniture;
  // room.objects index for furniture; for an element, its index among the room's
  // elements of the same kind (the k-th wall, door or window in room.elements order);
  // for walls taken from the floor polygon (rooms listing no wall element), the edge
  // index k of the polygon edge from vertex k to vertex k+1.
  int source = -1;
  bool operator==(const Node& o) const {
    return id == o.id && label == o.label && kind == o.kind && source == o.source;
  }
};

struct RelationEdge {
  int subj = -1;  // node index of A
  int ref = -1;   // node index of B (the frame)
  Category cat = Category::Direction;
  int sub = 0;  // 1..num_values(cat)
  bool operator==(const RelationEdge& o) const {
    return subj == o.subj && ref == o.ref && cat == o.cat && sub == o.sub;
  }
};

// A pair the graph rule keeps, with the categories it keeps it for (bit i set =
// Category i). Needed where None matters (entropy with None, VAE targets); edges
// alone do not say whether an absent alignment means "None" or "not retained".
struct RelationPair {
  int subj = -1, ref = -1;
  uint8_t categories = 0;
  bool operator==(const RelationPair& o) const {
    return subj == o.subj && ref == o.ref && categories == o.categories;
  }
};
inline uint8_t category_bit(Category c) { return uint8_t(1u << int(c)); }

struct RelationGraph {
  std::string room_uid;
  std::string room_type;
  std::vector<Node> nodes;          // furniture first, then elements
  std::vector<RelationEdge> edges;  // sorted by (cat, subj, ref)
  std::vector<RelationPair> pairs;  // filled by extraction; empty when read from edges only

  int num_furniture() const;
  // Index of the node with this id, or -1.
  int find(const std::string& id) const;
  // Subcategory of the edge (subj, ref, cat), or 0 (None) if there is none.
  int value(int subj, int ref, Category cat) const;
  // Sorts edges into the canonical order.
  void sort_edges();
  bool operator==(const RelationGraph& o) const {
    return room_uid == o.room_uid && room_type == o.room_type && nodes == o.nodes &&
           edges == o.edges;
  }
};

// The rows relation statistics and compliance are reported in (the paper's
// relational-consistency table): arch distance split into walls and doors/windows.
enum class ReportRow { Direction, Distance, Alignment, Symmetry, WallDistance, DoorWindowDistance };
constexpr int kNumReportRows = 6;
// "direction", "distance", "alignment", "symmetry", "wall_distance", "door_window_distance".
const char* report_row_name(ReportRow r);
// The row an edge of g counts in.
ReportRow report_row(const RelationGraph& g, const RelationEdge& e);
// The category a row is drawn from.
Category report_row_category(ReportRow r);

// Dense, batch-friendly view of a graph's furniture edges for the relation VAE:
// sub[(i * n + j) * kNumCategories + c] = subcategory of edge i -> j in category c
// (0 = None), for the first n furniture nodes; n may exceed num_furniture (padding
// stays None). Arch-distance edges are left out (their reference is an element).
std::vector<uint8_t> dense_furniture_relations(const RelationGraph& g, int n);

}  // namespace caslayout::relation
