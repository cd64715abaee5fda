#include "relation/graph_json.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <tuple>

#include "relation/graph_json_detail.h"

namespace caslayout::relation {

namespace detail {

using nlohmann::json;

std::string json_string(const std::string& s) { return json(s).dump(); }

namespace {

const Category kListed[] = {Category::Direction, Category::Distance, Category::Alignment,
                            Category::Symmetry, Category::ArchDistance};

std::string value_list(Category c) {
  std::string s;
  for (int v = 1; v <= num_values(c); ++v) {
    s += (v > 1 ? ", " : "") + std::string(value_name(c, v));
    if (std::string(prompt_value_name(c, v)) != value_name(c, v))
      s += std::string(" (or \"") + prompt_value_name(c, v) + "\")";
  }
  return s;
}

int swap_lr(Category c, int v) {
  if (c != Category::Direction) return v;
  if (v == int(Direction::Left)) return int(Direction::Right);
  if (v == int(Direction::Right)) return int(Direction::Left);
  return v;
}

// Splits "<label>_<k>" (k >= 1, decimal). Returns false if the id has no such suffix.
bool split_id(const std::string& id, std::string* label, int* k) {
  const auto us = id.rfind('_');
  if (us == std::string::npos || us == 0 || us + 1 == id.size()) return false;
  const std::string digits = id.substr(us + 1);
  if (digits.size() > 6 || digits[0] == '0') return false;
  for (char ch : digits)
    if (!std::isdigit(static_cast<unsigned char>(ch))) return false;
  *label = id.substr(0, us);
  *k = std::stoi(digits);
  return true;
}

std::vector<std::string> read_id_list(const json& arr, const std::string& source,
                                      const std::string& ptr) {
  if (!arr.is_array())
    fail_at(source, ptr, "expected an array of id strings, found " + json_brief(arr));
  std::vector<std::string> out;
  for (size_t i = 0; i < arr.size(); ++i) {
    if (!arr[i].is_string())
      fail_at(source, json_pointer_child(ptr, i),
              "expected an id string, found " + json_brief(arr[i]));
    out.push_back(arr[i].get<std::string>());
  }
  return out;
}

}  // namespace

GraphJsonResult graph_from_json(JsonObject& o, const json& j, const ZoneRules& rules,
                                const GraphJsonOptions& opt) {
  GraphJsonResult res;
  RelationGraph& g = res.graph;
  const std::string& src = o.source();
  auto warn = [&](const std::string& ptr, const std::string& what) {
    res.warnings.push_back(src + ": " + ptr + ": " + what);
  };

  // Objects: the LLM form's "object_list" or the VLM form's "step_1_objects".
  const char* obj_key = o.has("object_list") ? "object_list" : "step_1_objects";
  if (o.has("object_list") && o.has("step_1_objects"))
    o.fail("step_1_objects", "give either \"object_list\" or \"step_1_objects\", not both");
  o.touch("object_list");
  o.touch("step_1_objects");
  if (!o.has(obj_key))
    o.fail("object_list", "missing required field (the object ids, e.g. [\"sofa_1\"])");
  const std::string obj_ptr = o.pointer(obj_key);
  const auto ids = read_id_list(j.at(obj_key), src, obj_ptr);
  std::map<std::string, std::string> seen;  // id -> pointer of its first use
  for (size_t i = 0; i < ids.size(); ++i) {
    const std::string ptr = json_pointer_child(obj_ptr, i);
    std::string label;
    int k = 0;
    if (!split_id(ids[i], &label, &k))
      fail_at(src, ptr,
              "expected an object id \"<class>_<k>\" (k = 1, 2, ...), found \"" + ids[i] + "\"");
    if (rules.class_index(label) < 0) {
      std::string known;
      for (int c = 0; c < rules.num_classes(); ++c) known += (c ? ", " : "") + rules.class_name(c);
      fail_at(src, ptr,
              "unknown class \"" + label + "\" in id \"" + ids[i] + "\" (classes: " + known + ")");
    }
    if (!seen.emplace(ids[i], ptr).second)
      fail_at(src, ptr, "duplicate id \"" + ids[i] + "\" (first at " + seen[ids[i]] + ")");
    g.nodes.push_back(Node{ids[i], label, NodeKind::Furniture, int(i)});
  }
  if (o.has("element_list")) {
    const std::string el_ptr = o.pointer("element_list");
    const auto els = read_id_list(o.required("element_list"), src, el_ptr);
    for (size_t i = 0; i < els.size(); ++i) {
      const std::string ptr = json_pointer_child(el_ptr, i);
      std::string kind;
      int k = 0;
      NodeKind nk = NodeKind::Wall;
      bool ok = split_id(els[i], &kind, &k);
      if (ok && kind == "wall")
        nk = NodeKind::Wall;
      else if (ok && kind == "door")
        nk = NodeKind::Door;
      else if (ok && kind == "window")
        nk = NodeKind::Window;
      else
        ok = false;
      if (!ok)
        fail_at(src, ptr,
                "expected an element id \"wall_<k>\", \"door_<k>\" or \"window_<k>\", found \"" +
                    els[i] + "\"");
      if (!seen.emplace(els[i], ptr).second)
        fail_at(src, ptr, "duplicate id \"" + els[i] + "\" (first at " + seen[els[i]] + ")");
      g.nodes.push_back(Node{els[i], kind, nk, k - 1});
    }
  } else {
    o.touch("element_list");
  }
  std::map<std::string, int> node_of;
  for (size_t i = 0; i < g.nodes.size(); ++i) node_of[g.nodes[i].id] = int(i);

  const char* rel_key = o.has("relationships") ? "relationships" : "step_2_relationships";
  if (o.has("relationships") && o.has("step_2_relationships"))
    o.fail("step_2_relationships",
           "give either \"relationships\" or \"step_2_relationships\", not both");
  o.touch("relationships");
  o.touch("step_2_relationships");
  if (!o.has(rel_key)) return res;  // a graph with nodes only
  JsonObject rel(j.at(rel_key), src, o.pointer(rel_key));
  // (subj, ref, cat) -> (value, pointer); symmetry keyed by the unordered pair.
  std::map<std::tuple<int, int, int>, std::pair<int, std::string>> edge_at;
  for (Category c : kListed) {
    const char* cname = category_name(c);
    if (!rel.has(cname)) {
      rel.touch(cname);
      continue;
    }
    const json& arr = rel.required(cname);
    const std::string cptr = rel.pointer(cname);
    if (!arr.is_array())
      fail_at(src, cptr, "expected an array of [A, B, value] triplets, found " + json_brief(arr));
    for (size_t t = 0; t < arr.size(); ++t) {
      const std::string tptr = json_pointer_child(cptr, t);
      const json& tr = arr[t];
      if (!tr.is_array() || tr.size() != 3 || !tr[0].is_string() || !tr[1].is_string() ||
          !tr[2].is_string())
        fail_at(src, tptr, "expected a triplet of strings [A, B, value], found " + json_brief(tr));
      const std::string a = tr[0].get<std::string>(), b = tr[1].get<std::string>(),
                        v = tr[2].get<std::string>();
      auto ia = node_of.find(a), ib = node_of.find(b);
      if (ia == node_of.end())
        fail_at(src, json_pointer_child(tptr, 0),
                "unknown id \"" + a + "\" (not in " + obj_key + ")");
      if (ib == node_of.end())
        fail_at(src, json_pointer_child(tptr, 1),
                "unknown id \"" + b + "\" (not in " + obj_key +
                    (c == Category::ArchDistance ? " or element_list" : "") + ")");
      const Node& na = g.nodes[size_t(ia->second)];
      const Node& nb = g.nodes[size_t(ib->second)];
      if (na.kind != NodeKind::Furniture)
        fail_at(src, json_pointer_child(tptr, 0),
                "expected a furniture id, found element \"" + a + "\"");
      if (c == Category::ArchDistance && nb.kind == NodeKind::Furniture)
        fail_at(src, json_pointer_child(tptr, 1),
                "arch_distance needs a wall, door or window id, found \"" + b + "\"");
      if (c != Category::ArchDistance && nb.kind != NodeKind::Furniture)
        fail_at(src, json_pointer_child(tptr, 1),
                std::string(cname) + " relates two furniture items; \"" + b +
                    "\" is a building element (use arch_distance)");
      if (ia->second == ib->second)
        fail_at(src, tptr, "an object cannot relate to itself (\"" + a + "\")");
      int sub = parse_value(c, v);
      if (sub == 0) {
        std::string low = v;
        std::transform(low.begin(), low.end(), low.begin(),
                       [](unsigned char ch) { return char(std::tolower(ch)); });
        if (low == "none" || low == "no") {
          warn(json_pointer_child(tptr, 2),
               "value \"" + v + "\" means no relation; triplet skipped");
          continue;
        }
        fail_at(src, json_pointer_child(tptr, 2),
                "unknown " + std::string(cname) + " value \"" + v + "\" (expected one of " +
                    value_list(c) + ")");
      }
      if (opt.swap_left_right) sub = swap_lr(c, sub);
      int s = ia->second, r = ib->second;
      auto key = c == Category::Symmetry ? std::make_tuple(std::min(s, r), std::max(s, r), int(c))
                                         : std::make_tuple(s, r, int(c));
      auto prev = edge_at.find(key);
      if (prev != edge_at.end()) {
        if (prev->second.first != sub)
          fail_at(src, tptr,
                  "conflicts with " + prev->second.second +
                      " (same pair, same category, another value)");
        warn(tptr, "repeats " + prev->second.second + "; ignored");
        continue;
      }
      edge_at[key] = {sub, tptr};
      if (opt.check_sparsity && c != Category::ArchDistance) {
        const uint8_t allowed =
            rules.allowed_categories(rules.class_index(na.label), rules.class_index(nb.label));
        if (!(allowed & category_bit(c)))
          warn(tptr, std::string("the sparse rule keeps no ") + cname + " relation between a " +
                         na.label + " and a " + nb.label +
                         (allowed ? " (lamp pairs: alignment only)"
                                  : " (not in a common zone, not both anchors)"));
      }
      g.edges.push_back({s, r, c, sub});
    }
  }
  rel.finish();
  g.sort_edges();
  return res;
}

void append_graph_fields(std::string& out, const RelationGraph& g, const GraphJsonOptions& opt,
                         bool pretty, int indent) {
  const std::string pad(size_t(pretty ? indent : 0), ' ');
  const std::string pad2 = pad + (pretty ? "  " : "");
  const std::string pad3 = pad2 + (pretty ? "  " : "");
  const char* nl = pretty ? "\n" : "";
  const char* sep = pretty ? ", " : ",";
  const char* colon = pretty ? ": " : ":";
  auto id_list = [&](bool elements) {
    std::string s = "[";
    bool first = true;
    for (const auto& nd : g.nodes) {
      if ((nd.kind != NodeKind::Furniture) != elements) continue;
      s += (first ? "" : sep) + json_string(nd.id);
      first = false;
    }
    return s + "]";
  };
  const bool has_elements = g.nodes.size() > size_t(g.num_furniture());
  out += pad + "\"object_list\"" + colon + id_list(false) + "," + nl;
  if (has_elements) out += pad + "\"element_list\"" + colon + id_list(true) + "," + nl;
  out += pad + "\"relationships\"" + colon + "{" + nl;
  bool first_cat = true;
  for (Category c : kListed) {
    if (c == Category::ArchDistance && !has_elements) continue;
    if (!first_cat) out += std::string(",") + nl;
    first_cat = false;
    out += pad2 + json_string(category_name(c)) + colon + "[";
    bool first = true;
    for (const auto& e : g.edges) {
      if (e.cat != c) continue;
      const int sub = opt.swap_left_right ? swap_lr(c, e.sub) : e.sub;
      out += (first ? "" : ",");
      out += std::string(nl) + pad3 + "[" + json_string(g.nodes[size_t(e.subj)].id) + sep +
             json_string(g.nodes[size_t(e.ref)].id) + sep +
             json_string(opt.prompt_spelling ? prompt_value_name(c, sub) : value_name(c, sub)) +
             "]";
      first = false;
    }
    out += first ? "]" : std::string(nl) + pad2 + "]";
  }
  out += std::string(nl) + pad + "}";
}

}  // namespace detail

GraphJsonResult parse_graph_json(const std::string& text, const std::string& source,
                                 const ZoneRules& rules, const GraphJsonOptions& opt) {
  const nlohmann::json j = detail::parse_json_text(text, source);
  detail::JsonObject o(j, source, "");
  GraphJsonResult res = detail::graph_from_json(o, j, rules, opt);
  o.get("room_uid", &res.graph.room_uid);
  o.get("room_type", &res.graph.room_type);
  o.finish();
  return res;
}

GraphJsonResult read_graph_json(const std::string& path, const ZoneRules& rules,
                                const GraphJsonOptions& opt) {
  return parse_graph_json(detail::read_text_file(path), path, rules, opt);
}

std::string graph_to_json(const RelationGraph& g, const GraphJsonOptions& opt) {
  std::string out = "{\n";
  if (!g.room_uid.empty()) out += "  \"room_uid\": " + detail::json_string(g.room_uid) + ",\n";
  if (!g.room_type.empty()) out += "  \"room_type\": " + detail::json_string(g.room_type) + ",\n";
  detail::append_graph_fields(out, g, opt, true, 2);
  out += "\n}\n";
  return out;
}

void write_graph_json(const std::string& path, const RelationGraph& g,
                      const GraphJsonOptions& opt) {
  detail::write_text_file_atomic(path, graph_to_json(g, opt));
}

}  // namespace caslayout::relation
