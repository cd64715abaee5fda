#pragma once
// Internal: the graph-JSON reader and writer on nlohmann values, shared by the
// single-graph files (graph_json.cpp) and the per-room records (graph_records.cpp).
#include <nlohmann/json.hpp>
#include <string>

#include "relation/graph_json.h"
#include "relation/relations_json.h"

namespace caslayout::relation::detail {

// Reads the graph keys of `o` (object_list / step_1_objects, element_list,
// relationships / step_2_relationships). The caller reads its own keys and calls
// o.finish().
GraphJsonResult graph_from_json(JsonObject& o, const nlohmann::json& j, const ZoneRules& rules,
                                const GraphJsonOptions& opt);

// Appends the graph keys ("object_list", "element_list", "relationships") as JSON
// text. pretty = one triplet per line with `indent` spaces; otherwise one line.
void append_graph_fields(std::string& out, const RelationGraph& g, const GraphJsonOptions& opt,
                         bool pretty, int indent);

std::string json_string(const std::string& s);

}  // namespace caslayout::relation::detail
