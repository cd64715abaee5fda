#pragma once
// Relation graphs as JSON in the form of the paper's LLM/VLM outputs:
//   {"object_list": ["dining_table_1", "dining_chair_1", ...],
//    "element_list": ["wall_1", "door_1", ...],                      (our extension)
//    "relationships": {"direction": [["dining_chair_1", "dining_table_1", "front"], ...],
//                      "distance": [...], "alignment": [...], "symmetry": [...],
//                      "arch_distance": [["dining_chair_1", "wall_2", "adjacent"], ...]}}
// The VLM form ("step_1_objects", "step_2_relationships") is read as well. The k-th
// entry of object_list stands for object k of the layout; "door_2" for the layout's
// second door. docs/relations.md documents the form.
#include <string>
#include <vector>

#include "relation/relations.h"
#include "relation/sparse.h"

namespace caslayout::relation {

struct GraphJsonOptions {
  // The prompts' convention (+x = right): "left" and "right" are exchanged when
  // writing and when reading (docs/design/relations.md §1.3).
  bool swap_left_right = false;
  // Write the prompt spellings ("attach to", "edge-align", "x-align", "y-align", "yes").
  bool prompt_spelling = false;
  // Warn about furniture edges the sparse rule would not produce.
  bool check_sparsity = true;
};

struct GraphJsonResult {
  RelationGraph graph;
  std::vector<std::string> warnings;  // "<source>: <json pointer>: ..." lines
};

// Throws InputError (source + JSON pointer) for malformed JSON, unknown keys, ids
// that are not "<class>_<k>" with a class of the vocabulary, edges naming unknown
// ids, unknown values, and conflicting duplicate edges.
GraphJsonResult parse_graph_json(const std::string& text, const std::string& source,
                                 const ZoneRules& rules, const GraphJsonOptions& opt = {});
GraphJsonResult read_graph_json(const std::string& path, const ZoneRules& rules,
                                const GraphJsonOptions& opt = {});

// Canonical text: keys in the order above, one triplet per line, edges in the
// graph's canonical order. parse(write(g)) == g and write(parse(text)) == text for
// text written here.
std::string graph_to_json(const RelationGraph& g, const GraphJsonOptions& opt = {});
// Atomic write (FILE.tmp, then rename).
void write_graph_json(const std::string& path, const RelationGraph& g,
                      const GraphJsonOptions& opt = {});

}  // namespace caslayout::relation
