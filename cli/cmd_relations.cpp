// `caslayout relations extract | stats | graph | check`: the 3D-Front-Relationship
// data (relation graphs of real rooms), its statistics and entropies, single-room
// graph JSON in the paper's LLM/VLM form, and compliance of a layout with a graph.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/args.h"
#include "cli/command.h"
#include "cli/config_search.h"
#include "data/room_loader.h"
#include "relation/compliance.h"
#include "relation/entropy.h"
#include "relation/extract.h"
#include "relation/extract_checks.h"
#include "relation/graph_json.h"
#include "relation/graph_records.h"

namespace caslayout::cli {
namespace {

namespace fs = std::filesystem;
using namespace caslayout::relation;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Flags shared by the commands that read rooms.
struct RoomFlags {
  std::string room_type, split, config;
  void add(ArgParser& p, bool with_split) {
    p.option("--room-type", &room_type, "TYPE",
             "bedroom, livingroom or diningroom (default: detected)");
    if (with_split)
      p.option("--split", &split, "SPLIT", "keep only train, val, test or train+val rooms");
    p.option("--config", &config, "FILE",
             "relation config (default: configs/relations/<type>.json)");
  }
};

struct LoadedRooms {
  std::vector<data::Room> rooms;
  std::string room_type;
  double seconds = 0;
};

LoadedRooms load(const std::string& path, const RoomFlags& f, bool progress) {
  data::LoadOptions o;
  o.room_type = f.room_type;
  o.split = f.split;
  o.progress = progress;
  data::LoadReport rep;
  const auto t0 = Clock::now();
  LoadedRooms out;
  out.rooms = data::load_rooms(path, o, &rep);
  out.seconds = seconds_since(t0);
  for (const auto& s : rep.skipped)
    std::cerr << "warning: skipped " << s.source << ": " << s.reason << "\n";
  if (out.rooms.empty())
    throw InputError(SourceLoc{path, 0, 0, ""},
                     "expected rooms" + (f.split.empty() ? std::string() : " of split " + f.split) +
                         ", found none");
  out.room_type = f.room_type.empty() ? out.rooms.front().room_type : f.room_type;
  for (const auto& r : out.rooms)
    if (r.room_type != out.room_type)
      throw InputError(SourceLoc{path, 0, 0, ""}, "expected rooms of one type (" + out.room_type +
                                                      "), found room " + r.uid + " of type " +
                                                      r.room_type + "; pass --room-type");
  return out;
}

RelationExtractor make_extractor(const std::string& room_type, const std::string& config) {
  return RelationExtractor(resolve_relation_config(room_type, config, config_search_dirs()));
}

GraphKind parse_kind(const std::string& s) {
  if (s == "sparse") return GraphKind::Sparse;
  if (s == "dense") return GraphKind::Dense;
  throw UsageError("--graph expects sparse or dense, got \"" + s + "\"");
}

const data::Room& pick_room(const std::vector<data::Room>& rooms, const std::string& uid,
                            const std::string& path) {
  if (uid.empty()) {
    if (rooms.size() == 1) return rooms.front();
    throw UsageError(path + " holds " + std::to_string(rooms.size()) +
                     " rooms; pick one with --uid (first: " + rooms.front().uid + ")");
  }
  for (const auto& r : rooms)
    if (r.uid == uid) return r;
  throw InputError(SourceLoc{path, 0, 0, "--uid"}, "expected a room with uid \"" + uid +
                                                       "\", found none among " +
                                                       std::to_string(rooms.size()) + " rooms");
}

std::string pct(double x) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(1) << 100.0 * x << "%";
  return os.str();
}

std::string fixed(double x, int digits) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << x;
  return os.str();
}

// ---------------------------------------------------------------------------

int run_extract(const std::vector<std::string>& args) {
  ArgParser p("relations extract",
              "Extract the relation graphs of real rooms (the 3D-Front-Relationship data).");
  std::string src, out, kind_text = "sparse";
  RoomFlags rf;
  p.positional("DIR", &src, "rooms: an ATISS tree or room folder, or canonical room JSON");
  p.option("--out", &out, "FILE", "output JSON file (written atomically)");
  p.option("--graph", &kind_text, "KIND",
           "sparse (the paper's graph) or dense (every pair; ablation)");
  rf.add(p, true);
  p.epilog(
      "Writes one record per room: node ids, and the directed edges of every category as\n"
      "[subject, reference, value] triplets (docs/relations.md). Example:\n"
      "  caslayout relations extract data/livingroom --split train --out "
      "livingroom_train_relations.json");
  if (!p.parse(args)) return 0;
  if (out.empty()) throw UsageError("caslayout relations extract: --out FILE is required");
  const GraphKind kind = parse_kind(kind_text);
  LoadedRooms lr = load(src, rf, true);
  const RelationExtractor ex = make_extractor(lr.room_type, rf.config);
  std::cerr << "relations: loaded " << lr.rooms.size() << " " << lr.room_type << " rooms in "
            << fixed(lr.seconds, 2) << " s; extracting " << graph_kind_name(kind) << " graphs ("
            << ex.config().source << ")\n";
  RelationRecordsFile f;
  f.room_type = lr.room_type;
  f.kind = kind;
  const auto t0 = Clock::now();
  long edges[kNumReportRows] = {0};
  for (size_t i = 0; i < lr.rooms.size(); ++i) {
    const auto& r = lr.rooms[i];
    RelationRecord rec{r.split, ex.extract(r, kind)};
    for (const auto& e : rec.graph.edges) ++edges[int(report_row(rec.graph, e))];
    f.records.push_back(std::move(rec));
  }
  const double secs = seconds_since(t0);
  write_relation_records(out, f, ex.config());
  std::cout << "edges:";
  for (int k = 0; k < kNumReportRows; ++k)
    std::cout << " " << report_row_name(ReportRow(k)) << " " << edges[k];
  std::cout << "\nextracted " << f.records.size() << " rooms in " << fixed(secs, 3) << " s -> "
            << out << "\n";
  return 0;
}

// ---------------------------------------------------------------------------

void print_values(const RelationStats& st, ReportRow row, std::ostream& os) {
  const Category c = report_row_category(row);
  const auto counts = st.value_counts(row);
  long total = 0;
  for (long n : counts) total += n;
  os << "    " << std::left << std::setw(22) << report_row_name(row) << std::right;
  if (!total) {
    os << "(none)\n";
    return;
  }
  for (size_t v = 0; v < counts.size(); ++v) {
    if (v == 0 && counts[0] == 0) continue;
    os << " " << (v == 0 ? "none" : value_name(c, int(v))) << " "
       << pct(double(counts[v]) / double(total));
  }
  os << "  (" << total << ")\n";
}

// docs/design/relations.md §1.4: the front axis' sign must be right before any label
// means anything. Prints the checks; false when one failed.
bool print_frame_checks(const FrameChecks& checks, std::ostream& os) {
  bool frame_ok = true;
  os << "frame checks:\n";
  if (checks.chair_table_pairs) {
    const bool ok = checks.facing_rate() > 0.9;
    frame_ok = frame_ok && ok;
    os << "  dining chairs facing a table within 1.5 m: " << pct(checks.facing_rate()) << " of "
       << checks.chair_table_pairs << " pairs (need > 90%) " << (ok ? "ok" : "FAILED") << "\n";
  }
  const long ns = checks.nightstands_left + checks.nightstands_right;
  if (ns) {
    const bool ok = checks.left_share() > 0.3 && checks.left_share() < 0.7;
    frame_ok = frame_ok && ok;
    os << "  nightstands left / right of a bed: " << pct(checks.left_share()) << " / "
       << pct(1 - checks.left_share()) << " of " << ns << " (need roughly 50/50) "
       << (ok ? "ok" : "FAILED") << "\n";
  }
  if (!checks.chair_table_pairs && !ns)
    os << "  (no dining chair-table or nightstand-bed pairs to check)\n";
  return frame_ok;
}

void print_zone_instances(const RelationExtractor& ex, const std::vector<long>& instances,
                          const std::vector<long>& anchored, std::ostream& os) {
  os << "\nzone instances (sparse graph):\n";
  for (int z = 0; z < ex.rules().num_zones(); ++z) {
    if (ex.rules().zone(z).role != ZoneRole::Primary) continue;
    const long n = instances[size_t(z)];
    os << "  " << std::left << std::setw(10) << ex.rules().zone(z).name << std::right << " " << n
       << " instances, " << (n ? pct(double(anchored[size_t(z)]) / double(n)) : std::string("-"))
       << " with an anchor\n";
  }
}

// Mean and count-weighted entropies per category, dense against sparse.
void print_entropies(const RelationStats& dense, const RelationStats& sparse, int min_count, std::ostream& os) {
  os << "\nentropy in bits (n = class pairs"
     << (min_count > 1 ? " seen at least " + std::to_string(min_count) + " times" : "") << "):\n"
     << "  row                         dense H  sparse H   dense Hw  sparse Hw   dense n  sparse "
        "n\n";
  for (int k = 0; k < kNumReportRows; ++k) {
    const ReportRow row = ReportRow(k);
    const bool has_none = row == ReportRow::Alignment || row == ReportRow::Symmetry;
    for (bool none : {false, true}) {
      if (none && !has_none) continue;
      const EntropyResult d = dense.entropy(row, none, min_count);
      const EntropyResult s = sparse.entropy(row, none, min_count);
      std::string name = std::string(report_row_name(row)) + (none ? " (+none)" : "");
      os << "  " << std::left << std::setw(26) << name << std::right << std::setw(9)
         << fixed(d.mean_bits, 3) << std::setw(10) << fixed(s.mean_bits, 3) << std::setw(11)
         << fixed(d.weighted_bits, 3) << std::setw(11) << fixed(s.weighted_bits, 3) << std::setw(10)
         << d.class_pairs << std::setw(10) << s.class_pairs << "\n";
    }
  }
}

int run_stats(const std::vector<std::string>& args) {
  ArgParser p("relations stats",
              "Relation frequencies and entropies of real rooms, dense against sparse.");
  std::string src;
  double center_tol = 0.10;  // the shipped configs' value; applied only when given
  int min_count = 1;
  bool both = false;
  RoomFlags rf;
  p.positional("DIR", &src, "rooms: an ATISS tree or room folder, or canonical room JSON");
  p.option("--center-tol", &center_tol, "M",
           "override align.center_tol_m (docs/design/relations.md asks for 0.05 and 0.10)");
  p.option("--min-pair-count", &min_count, "N", "entropy over class pairs seen at least N times");
  p.flag("--both-directions", &both,
         "ablation: every kept pair in both directions (edges.direction_rule both)");
  rf.add(p, true);
  p.epilog(
      "Entropy H (docs/design/relations.md §7) is the mean over ordered class pairs (class of subject, class "
      "of\n"
      "reference) of the entropy of the category's values; Hw weights the pairs by their counts.\n"
      "Alignment and symmetry are shown without and with None (a kept pair with no such "
      "relation).\n"
      "Example: caslayout relations stats data/livingroom --split train");
  if (!p.parse(args)) return 0;
  LoadedRooms lr = load(src, rf, true);
  RelationConfig cfg = resolve_relation_config(lr.room_type, rf.config, config_search_dirs());
  if (p.given("--center-tol")) {
    if (!(center_tol > 0)) throw UsageError("--center-tol expects a positive number of metres");
    cfg.align.center_tol_m = center_tol;
  }
  if (min_count < 1) throw UsageError("--min-pair-count expects N >= 1");
  if (both) cfg.edges.direction_rule = DirectionRule::Both;
  const RelationExtractor ex(cfg);
  RelationStats dense(cfg.classes), sparse(cfg.classes);
  FrameChecks checks;
  std::vector<long> instances(size_t(ex.rules().num_zones()), 0),
      anchored(size_t(ex.rules().num_zones()), 0);
  double t_dense = 0, t_sparse = 0;
  for (const auto& r : lr.rooms) {
    auto t0 = Clock::now();
    dense.add(ex.extract(r, GraphKind::Dense));
    t_dense += seconds_since(t0);
    std::vector<ZoneInstance> inst;
    t0 = Clock::now();
    sparse.add(ex.extract(r, GraphKind::Sparse, &inst));
    t_sparse += seconds_since(t0);
    for (const auto& z : inst) {
      ++instances[size_t(z.zone)];
      anchored[size_t(z.zone)] += !z.anchors.empty();
    }
    checks.add(frame_checks(r));
  }
  std::ostream& os = std::cout;
  os << "relations stats: " << lr.rooms.size() << " " << lr.room_type << " rooms"
     << (rf.split.empty() ? "" : " (" + rf.split + ")") << " from " << src << "\n"
     << "config: " << cfg.source
     << (p.given("--center-tol") ? " with center_tol_m " + fixed(center_tol, 3) : "")
     << (both ? ", both directions" : "") << "\nextraction: dense " << fixed(t_dense, 3)
     << " s, sparse " << fixed(t_sparse, 3) << " s (loading " << fixed(lr.seconds, 2) << " s)\n\n";

  const bool frame_ok = print_frame_checks(checks, os);
  print_zone_instances(ex, instances, anchored, os);
  print_entropies(dense, sparse, min_count, os);
  os << "\nvalue frequencies, dense:\n";
  for (int k = 0; k < kNumReportRows; ++k) print_values(dense, ReportRow(k), os);
  os << "value frequencies, sparse:\n";
  for (int k = 0; k < kNumReportRows; ++k) print_values(sparse, ReportRow(k), os);
  // The report above says which check failed; the data is what is wrong (exit 2).
  if (!frame_ok)
    throw InputError(SourceLoc{src, 0, 0, ""},
                     "frame checks FAILED: the data's front axis or left/right convention does not match "
                     "docs/design/relations.md §1.2, so direction labels are wrong");
  return 0;
}

// ---------------------------------------------------------------------------

int run_graph(const std::vector<std::string>& args) {
  ArgParser p("relations graph",
              "Write one room's relation graph as JSON in the paper's LLM/VLM output form.");
  std::string src, uid, out, kind_text = "sparse";
  bool prompt = false, swap = false;
  RoomFlags rf;
  p.positional("ROOM", &src, "rooms: an ATISS room folder or tree, or canonical room JSON");
  p.option("--uid", &uid, "UID", "the room to use when ROOM holds several");
  p.option("--out", &out, "FILE", "output file (default: standard output)");
  p.option("--graph", &kind_text, "KIND", "sparse or dense");
  p.flag("--prompt-spelling", &prompt,
         "write \"attach to\", \"edge-align\", \"x-align\", \"y-align\", \"yes\"");
  p.flag("--swap-left-right", &swap,
         "the prompts' convention: +X is the object's right (docs/design/relations.md §1.3)");
  rf.add(p, false);
  if (!p.parse(args)) return 0;
  const GraphKind kind = parse_kind(kind_text);
  LoadedRooms lr = load(src, rf, false);
  const data::Room& r = pick_room(lr.rooms, uid, src);
  const RelationExtractor ex = make_extractor(r.room_type, rf.config);
  GraphJsonOptions opt;
  opt.prompt_spelling = prompt;
  opt.swap_left_right = swap || ex.config().frame.swap_left_right;
  const RelationGraph g = ex.extract(r, kind);
  if (out.empty()) {
    std::cout << graph_to_json(g, opt);
  } else {
    write_graph_json(out, g, opt);
    std::cout << "wrote the " << graph_kind_name(kind) << " graph of " << r.uid << " ("
              << g.num_furniture() << " objects, " << g.edges.size() << " edges) to " << out
              << "\n";
  }
  return 0;
}

// ---------------------------------------------------------------------------

int run_check(const std::vector<std::string>& args) {
  ArgParser p("relations check",
              "Compliance of a layout with a relation graph (fraction of edges reproduced).");
  std::string graph_path, src, uid;
  bool swap = false, edges = false;
  RoomFlags rf;
  p.positional("GRAPH", &graph_path,
               "graph JSON (LLM/VLM form); entry k of object_list is object k of the room");
  p.option("--room", &src, "ROOM",
           "the layout: an ATISS room folder or tree, or canonical room JSON");
  p.option("--uid", &uid, "UID", "the room to use when ROOM holds several");
  p.flag("--swap-left-right", &swap, "GRAPH uses the prompts' convention (+X = right)");
  p.flag("--edges", &edges, "also list every edge the layout does not meet, with the value it has");
  rf.add(p, false);
  p.epilog(
      "Prints the graph's warnings (edges the sparse rule would not produce) and, per category, "
      "how many\n"
      "edges the layout satisfies when its relations are measured with the same extractor.\n"
      "Example: caslayout relations graph room/ --out g.json && caslayout relations check g.json "
      "--room room/");
  if (!p.parse(args)) return 0;
  if (src.empty()) throw UsageError("caslayout relations check: --room ROOM is required");
  LoadedRooms lr = load(src, rf, false);
  const data::Room& r = pick_room(lr.rooms, uid, src);
  const RelationExtractor ex = make_extractor(r.room_type, rf.config);
  GraphJsonOptions opt;
  opt.swap_left_right = swap || ex.config().frame.swap_left_right;
  const GraphJsonResult gr = read_graph_json(graph_path, ex.rules(), opt);
  for (const auto& w : gr.warnings) std::cerr << "warning: " << w << "\n";
  const ComplianceReport rep = score_compliance(gr.graph, r, ex);
  std::cout << "compliance of " << r.uid << " with " << graph_path << ":\n";
  for (int k = 0; k < kNumReportRows; ++k) {
    const RowCount& c = rep.rows[size_t(k)];
    std::cout << "  " << std::left << std::setw(22) << report_row_name(ReportRow(k)) << std::right;
    if (c.total)
      std::cout << std::setw(8) << pct(c.rate()) << "  (" << c.satisfied << "/" << c.total << ")\n";
    else
      std::cout << "       -  (no edges)\n";
  }
  const RowCount all = rep.overall();
  std::cout << "  " << std::left << std::setw(22) << "all" << std::right << std::setw(8)
            << pct(all.rate()) << "  (" << all.satisfied << "/" << all.total << ")\n";
  if (edges) {
    std::cout << "edges not met (subject -> reference: category wanted, has):\n";
    const RelationGraph& g = gr.graph;
    for (size_t k = 0; k < g.edges.size(); ++k) {
      const RelationEdge& e = g.edges[k];
      if (rep.got[k] == e.sub) continue;
      std::cout << "  " << g.nodes[size_t(e.subj)].id << " -> " << g.nodes[size_t(e.ref)].id << ": "
                << category_name(e.cat) << " " << value_name(e.cat, e.sub) << ", has "
                << (rep.got[k] ? value_name(e.cat, rep.got[k]) : "None") << "\n";
    }
  }
  return 0;
}

}  // namespace

CL_COMMAND("relations extract",
           "extract relation graphs of real rooms (3D-Front-Relationship JSON)", run_extract);
CL_COMMAND("relations stats", "relation frequencies, zone counts and entropies, dense vs sparse",
           run_stats);
CL_COMMAND("relations graph", "one room's relation graph as LLM/VLM-form JSON", run_graph);
CL_COMMAND("relations check", "compliance of a layout with a relation graph", run_check);

}  // namespace caslayout::cli
