// `caslayout data import | inspect | stats`: reading 3D-FRONT-derived rooms
// (ATISS trees, raw 3D-FRONT houses, canonical JSON) and reporting on them.
// `data render` lives in cmd_data_render.cpp.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include "cli/args.h"
#include "cli/command.h"
#include "data/data_config.h"
#include "data/dataset_stats.h"
#include "data/file_util.h"
#include "data/room_json.h"
#include "data/room_loader.h"
#include "data/vocab.h"

namespace caslayout::cli {
namespace {

using namespace caslayout::data;

// Groups "reason" strings by their first words, so 300 skipped rooms print as
// a few lines ("unknown class: 280", ...).
std::string reason_key(const std::string& why) {
  // "file: field: message" -> "field: message" without numbers.
  std::string s = why;
  size_t p = s.find(".npz: ");
  if (p != std::string::npos) s = s.substr(p + 6);
  std::string out;
  for (char c : s) out += (c >= '0' && c <= '9') ? '#' : c;
  if (out.size() > 90) out = out.substr(0, 90) + "...";
  return out;
}

void print_skipped(const LoadReport& rep, std::ostream& os, size_t max_each = 5) {
  if (rep.skipped.empty()) return;
  std::map<std::string, std::vector<const SkippedRoom*>> groups;
  for (const auto& s : rep.skipped) groups[reason_key(s.reason)].push_back(&s);
  os << rep.skipped.size() << " rooms skipped:\n";
  for (const auto& [k, v] : groups) {
    os << "  " << v.size() << " x " << k << "\n";
    for (size_t i = 0; i < v.size() && i < max_each; ++i) os << "      " << v[i]->source << ": " << v[i]->reason << "\n";
  }
}

// Rooms removed on purpose (filter rules, split selection), counted per rule.
void print_filtered(const LoadReport& rep, std::ostream& os) {
  if (rep.filtered.empty()) return;
  std::map<std::string, size_t> rules;
  for (const auto& f : rep.filtered) {
    std::string r = f.reason;
    if (r.rfind("atiss filter: ", 0) == 0) {
      std::stringstream ss(r.substr(14));
      for (std::string w; std::getline(ss, w, ';');) rules["atiss filter: " + w]++;
    } else {
      rules[r]++;
    }
  }
  os << rep.filtered.size() << " rooms removed by the filter / selection (a room can break several rules):\n";
  for (const auto& [k, n] : rules) os << "  " << n << " x " << k << "\n";
}

void print_warnings(const LoadReport& rep, std::ostream& os, size_t max_n = 10) {
  for (size_t i = 0; i < rep.warnings.size() && i < max_n; ++i) os << "warning: " << rep.warnings[i] << "\n";
  if (rep.warnings.size() > max_n) os << "warning: ... " << rep.warnings.size() - max_n << " more warnings\n";
}

LoadOptions common_options(ArgParser& p, std::string* room_type, std::string* split, std::string* filter,
                           bool* strict, std::string* models, std::string* cats, std::string* config) {
  p.option("--room-type", room_type, "TYPE", "bedroom, livingroom or diningroom (default: detected)");
  p.option("--split", split, "SPLIT", "keep only train, val, test or train+val rooms");
  p.option("--filter", filter, "NAME", "\"atiss\": keep only rooms passing ATISS's filter (docs/design/data.md §5.2)");
  p.flag("--strict", strict, "stop at the first bad room instead of skipping it");
  p.option("--models-csv", models, "FILE", "raw 3D-FRONT: the 3D-FUTURE Models.csv (model bounding boxes)");
  p.option("--categories-csv", cats, "FILE", "raw 3D-FRONT: ModelCategoryMapping.csv (model categories)");
  p.option("--config", config, "FILE", "data config (default: the built-in configs/data/<type>.json)");
  return {};
}

struct CommonFlags {
  std::string room_type, split, filter, models, cats, config;
  bool strict = false;
  DataConfig cfg;
  void add(ArgParser& p) { common_options(p, &room_type, &split, &filter, &strict, &models, &cats, &config); }
  LoadOptions options() {
    LoadOptions o;
    o.room_type = room_type;
    o.split = split;
    o.filter = filter;
    o.strict = strict;
    o.models_csv = models;
    o.categories_csv = cats;
    if (!config.empty()) {
      cfg = load_data_config(config);
      o.config = &cfg;
      if (o.room_type.empty()) o.room_type = cfg.room_type;
    }
    return o;
  }
};

int run_import(const std::vector<std::string>& args) {
  ArgParser p("data import", "Convert 3D-FRONT-derived rooms to canonical room JSON (one file per split).");
  std::string src, out, format = "json";
  bool verify = false;
  CommonFlags cf;
  p.positional("SRC", &src, "ATISS tree or room folder, folder of raw 3D-FRONT house JSONs, or canonical JSON");
  p.option("--out", &out, "DIR", "output directory (created if missing)");
  p.option("--format", &format, "FMT", "json (one document per split) or jsonl (one room per line)");
  p.flag("--verify-masks", &verify, "ATISS: compare each room_mask.png with the rasterised floor");
  cf.add(p);
  p.epilog(
      "Writes DIR/<room_type>_<split>.json (or .jsonl), atomically. The last line printed is\n"
      "\"imported N rooms (M skipped)\". Examples:\n"
      "  caslayout data import samples/ssr3dfront/bedroom --out rooms/bedroom\n"
      "  caslayout data import houses/ --models-csv Models.csv --categories-csv ModelCategoryMapping.csv --out rooms/raw");
  if (!p.parse(args)) return 0;
  if (out.empty()) throw UsageError("caslayout data import: --out DIR is required");
  if (format != "json" && format != "jsonl")
    throw UsageError("caslayout data import: --format expects json or jsonl, got \"" + format + "\"");
  LoadOptions o = cf.options();
  o.verify_masks = verify;
  o.progress = true;
  auto t0 = std::chrono::steady_clock::now();
  LoadReport rep;
  std::vector<Room> rooms = load_rooms(src, o, &rep);
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  print_warnings(rep, std::cerr);
  print_skipped(rep, std::cout);
  print_filtered(rep, std::cout);
  // One output file per (room type, split).
  std::map<std::pair<std::string, std::string>, std::vector<Room>> groups;
  for (auto& r : rooms) groups[{r.room_type, r.split.empty() ? "nosplit" : r.split}].push_back(std::move(r));
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (!is_directory(out)) throw InputError(SourceLoc{out, 0, 0, "--out"}, "cannot create the output directory");
  size_t total = 0;
  for (const auto& [key, rs] : groups) {
    std::string file = join_path(out, key.first + "_" + key.second + "." + format);
    write_file_atomic(file, format == "json" ? rooms_to_document(rs, key.first) : rooms_to_jsonl(rs));
    std::cout << "wrote " << file << " (" << rs.size() << " rooms)\n";
    total += rs.size();
  }
  if (verify && !rep.mask_agreement.empty()) {
    double lo = 1, sum = 0;
    for (const auto& [uid, a] : rep.mask_agreement) lo = std::min(lo, a), sum += a;
    std::cout << std::fixed << std::setprecision(4) << "room_mask.png agreement: mean "
              << 100 * sum / rep.mask_agreement.size() << "%, min " << 100 * lo << "% over "
              << rep.mask_agreement.size() << " rooms\n";
  }
  std::cerr << std::fixed << std::setprecision(2) << "read " << rep.candidates << " rooms in " << secs << " s\n";
  std::cout << "imported " << total << " rooms (" << rep.skipped.size() << " skipped)\n";
  return 0;
}

void print_counts(const DatasetStats& st, std::ostream& os) {
  os << "rooms: " << st.rooms << "  (";
  bool first = true;
  for (const auto& [k, v] : st.rooms_per_split) os << (first ? "" : ", ") << k << " " << v, first = false;
  os << ")\nobjects: " << st.objects << "\n";
  os << "objects per class:\n";
  for (const auto& [c, n] : classes_by_count(st)) os << "  " << std::left << std::setw(20) << c << std::right << n << "\n";
  os << "objects per room:";
  for (const auto& [n, rooms] : st.objects_per_room) os << " " << n << ":" << rooms;
  os << "\nbuilding elements:";
  for (const auto& k : {"wall", "door", "window"}) os << " " << k << " " << (st.elements.count(k) ? st.elements.at(k) : 0);
  os << " (max " << st.max_elements << " per room)\n";
  os << std::setprecision(4) << "translation bounds [x y z]: min [" << st.bounds_translations[0] << ", "
     << st.bounds_translations[1] << ", " << st.bounds_translations[2] << "] max [" << st.bounds_translations[3]
     << ", " << st.bounds_translations[4] << ", " << st.bounds_translations[5] << "]\n";
  os << "half-size bounds [x y z]:   min [" << st.bounds_sizes[0] << ", " << st.bounds_sizes[1] << ", "
     << st.bounds_sizes[2] << "] max [" << st.bounds_sizes[3] << ", " << st.bounds_sizes[4] << ", "
     << st.bounds_sizes[5] << "]\n";
}

const Vocab& vocab_for(const LoadReport& rep, const CommonFlags& cf) {
  if (!cf.config.empty()) return cf.cfg.vocab;
  if (rep.room_type.empty())
    throw InputError(SourceLoc{"", 0, 0, "--room-type"}, "the rooms have several room types; pass --room-type");
  return builtin_vocab(rep.room_type);
}

int run_inspect(const std::vector<std::string>& args) {
  ArgParser p("data inspect", "Summarise rooms and list every problem found (counts, classes, sizes).");
  std::string path;
  bool verify = false;
  CommonFlags cf;
  p.positional("PATH", &path, "anything `data import` reads");
  p.flag("--verify-masks", &verify, "ATISS: compare each room_mask.png with the rasterised floor");
  cf.add(p);
  if (!p.parse(args)) return 0;
  LoadOptions o = cf.options();
  o.verify_masks = verify;
  LoadReport rep;
  std::vector<Room> rooms = load_rooms(path, o, &rep);
  std::cout << "format: " << rep.format << "\nroom type: " << (rep.room_type.empty() ? "mixed" : rep.room_type)
            << "\ncandidates: " << rep.candidates << ", skipped: " << rep.skipped.size()
            << ", filtered: " << rep.filtered.size() << "\n";
  print_filtered(rep, std::cout);
  if (!rooms.empty()) print_counts(compute_stats(rooms, vocab_for(rep, cf)), std::cout);
  if (!rep.mask_agreement.empty()) {
    double lo = 1, sum = 0;
    std::string worst;
    for (const auto& [uid, a] : rep.mask_agreement) {
      sum += a;
      if (a < lo) lo = a, worst = uid;
    }
    std::cout << std::setprecision(6) << "room_mask.png agreement: mean " << 100 * sum / rep.mask_agreement.size()
              << "%, min " << 100 * lo << "% (" << worst << ")\n";
  }
  print_warnings(rep, std::cout, 50);
  print_skipped(rep, std::cout, 20);
  std::cout << (rep.skipped.empty() ? "no problems found\n" : "problems found\n");
  return rep.skipped.empty() ? 0 : 1;
}

int run_stats(const std::vector<std::string>& args) {
  ArgParser p("data stats", "Dataset statistics like dataset_stats.txt: class frequencies, bounds, objects per room.");
  std::string path, out;
  CommonFlags cf;
  p.positional("DIR", &path, "anything `data import` reads");
  p.option("--out", &out, "FILE", "also write the statistics as JSON (ATISS dataset_stats.txt keys)");
  cf.add(p);
  if (!p.parse(args)) return 0;
  LoadReport rep;
  std::vector<Room> rooms = load_rooms(path, cf.options(), &rep);
  DatasetStats st = compute_stats(rooms, vocab_for(rep, cf));
  print_counts(st, std::cout);
  if (!rep.skipped.empty()) std::cout << rep.skipped.size() << " rooms skipped (see `caslayout data inspect`)\n";
  if (!out.empty()) {
    write_file_atomic(out, stats_to_atiss_json(st).dump() + "\n");
    std::cout << "wrote " << out << "\n";
  }
  return 0;
}

}  // namespace

CL_COMMAND("data import", "convert ATISS trees / raw 3D-FRONT houses to canonical room JSON", run_import);
CL_COMMAND("data inspect", "summarise rooms and report every problem found", run_inspect);
CL_COMMAND("data stats", "class frequencies, bounds and objects per room (dataset_stats.txt style)", run_stats);

}  // namespace caslayout::cli
