#include "relation/graph_records.h"

#include "relation/graph_json_detail.h"

namespace caslayout::relation {

namespace {
constexpr const char* kFormat = "caslayout-relations";
constexpr int kVersion = 1;
}  // namespace

std::string relation_records_to_json(const RelationRecordsFile& f, const RelationConfig& cfg) {
  using detail::json_string;
  std::string out =
      "{\"format\": \"" + std::string(kFormat) + "\", \"version\": " + std::to_string(kVersion) +
      ", \"room_type\": " + json_string(f.room_type) + ", \"graph\": \"" + graph_kind_name(f.kind) +
      "\",\n \"config\": " + relation_config_to_json(cfg, -1) + ",\n \"rooms\": [";
  GraphJsonOptions opt;  // records always use the main-text frame and canonical spellings
  for (size_t i = 0; i < f.records.size(); ++i) {
    const auto& r = f.records[i];
    out += i ? ",\n" : "\n";
    out += "{\"uid\":" + json_string(r.graph.room_uid) + ",\"split\":" + json_string(r.split) + ",";
    detail::append_graph_fields(out, r.graph, opt, false, 0);
    out += "}";
  }
  out += "\n]}\n";
  return out;
}

void write_relation_records(const std::string& path, const RelationRecordsFile& f,
                            const RelationConfig& cfg) {
  detail::write_text_file_atomic(path, relation_records_to_json(f, cfg));
}

RelationRecordsFile parse_relation_records(const std::string& text, const std::string& source,
                                           const ZoneRules& rules) {
  const nlohmann::json j = detail::parse_json_text(text, source);
  detail::JsonObject o(j, source, "");
  RelationRecordsFile f;
  const std::string format = o.get_string("format");
  if (format != kFormat)
    o.fail("format", std::string("expected \"") + kFormat + "\", found \"" + format + "\"");
  const auto& version = o.required("version");
  if (!version.is_number_integer() || version.get<long long>() != kVersion)
    o.fail("version",
           "expected " + std::to_string(kVersion) + ", found " + detail::json_brief(version));
  f.room_type = o.get_string("room_type");
  const std::string kind = o.get_string("graph");
  if (kind == "sparse")
    f.kind = GraphKind::Sparse;
  else if (kind == "dense")
    f.kind = GraphKind::Dense;
  else
    o.fail("graph", "expected \"sparse\" or \"dense\", found \"" + kind + "\"");
  o.touch("config");
  const auto& rooms = o.required("rooms");
  if (!rooms.is_array()) o.fail("rooms", "expected an array of room records");
  GraphJsonOptions opt;
  opt.check_sparsity = false;  // dense files legitimately hold every pair
  for (size_t i = 0; i < rooms.size(); ++i) {
    detail::JsonObject r(rooms[i], source, detail::json_pointer_child("/rooms", i));
    RelationRecord rec;
    rec.graph = detail::graph_from_json(r, rooms[i], rules, opt).graph;
    rec.graph.room_uid = r.get_string("uid");
    rec.graph.room_type = f.room_type;
    r.get("split", &rec.split);
    r.finish();
    f.records.push_back(std::move(rec));
  }
  o.finish();
  return f;
}

RelationRecordsFile read_relation_records(const std::string& path, const ZoneRules& rules) {
  return parse_relation_records(detail::read_text_file(path), path, rules);
}

}  // namespace caslayout::relation
