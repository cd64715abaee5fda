#pragma once
// The 3D-Front-Relationship data: one JSON file per room type and graph kind,
// holding one record per room (its uid, split and relation graph in the graph-JSON
// form of graph_json.h). Rooms are written one per line so the file greps and
// diffs well:
//   {"format": "caslayout-relations", "version": 1, "room_type": "livingroom",
//    "graph": "sparse", "config": {...settings used...},
//    "rooms": [
//   {"uid": "...", "split": "train", "object_list": [...], "element_list": [...],
//    "relationships": {...}},
//   ...]}
#include <string>
#include <vector>

#include "relation/relation_config.h"
#include "relation/relations.h"
#include "relation/sparse.h"

namespace caslayout::relation {

struct RelationRecord {
  std::string split;    // "train", "val", "test" or ""
  RelationGraph graph;  // graph.room_uid is the record's uid
  bool operator==(const RelationRecord& o) const { return split == o.split && graph == o.graph; }
};

struct RelationRecordsFile {
  std::string room_type;
  GraphKind kind = GraphKind::Sparse;
  std::vector<RelationRecord> records;
};

std::string relation_records_to_json(const RelationRecordsFile& f, const RelationConfig& cfg);
// Atomic write (FILE.tmp, then rename).
void write_relation_records(const std::string& path, const RelationRecordsFile& f,
                            const RelationConfig& cfg);

// Reads a records file; every graph is validated against the vocabulary of `rules`
// (unknown ids or values are InputErrors naming the file and JSON pointer). The
// echoed "config" block is accepted as it is, not re-validated.
RelationRecordsFile parse_relation_records(const std::string& text, const std::string& source,
                                           const ZoneRules& rules);
RelationRecordsFile read_relation_records(const std::string& path, const ZoneRules& rules);

}  // namespace caslayout::relation
