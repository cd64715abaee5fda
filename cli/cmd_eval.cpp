// `caslayout eval`: the paper's metrics (docs/design/metrics.md) of a generated room set
// against a real one, printed as a table and written as metrics.json.
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>

#include "cli/args.h"
#include "cli/command.h"
#include "cli/config_search.h"
#include "cli/json_out.h"
#include "data/vocab.h"
#include "eval/evaluate.h"
#include "eval/metric_diversity.h"
#include "eval/report_table.h"
#include "eval/room_sets.h"
#include "relation/graph_records.h"
#include "relation/relation_config.h"

namespace caslayout::cli {
namespace {

namespace fs = std::filesystem;

// The input graphs of the generated rooms for compliance: "self" (their own
// extraction), "real" (the real room each sample came from, by source uid) or a
// caslayout-relations file (by uid or source uid). records and by_uid hold the graphs.
void attach_input_graphs(const std::string& graphs, const std::string& sep, const eval::RoomSet& real,
                         const eval::RoomSet& gen, const eval::RoomSetSpec& real_spec,
                         const relation::RelationExtractor* extractor, relation::RelationRecordsFile* records_out,
                         std::map<std::string, const relation::RelationGraph*>* by_uid_out, eval::EvalInputs* in_out) {
  relation::RelationRecordsFile& records = *records_out;
  std::map<std::string, const relation::RelationGraph*>& by_uid = *by_uid_out;
  eval::EvalInputs& in = *in_out;
  if (graphs == "self") {
    in.gen_graphs_self = true;
  } else if (graphs == "real" && extractor) {
    // Input graphs = the relations of the real room each sample came from.
    std::map<std::string, const data::Room*> real_by_uid;
    for (const auto& r : real.rooms) real_by_uid[r.uid] = &r;
    std::vector<const data::Room*> src;
    for (const auto& r : gen.rooms) {
      auto it = real_by_uid.find(eval::source_uid(r.uid, sep));
      src.push_back(it == real_by_uid.end() ? nullptr : it->second);
      if (src.back()) records.records.push_back({src.back()->split, extractor->extract(*src.back(), relation::GraphKind::Sparse)});
    }
    // Pointers into records are taken once it no longer grows.
    size_t k = 0;
    for (const auto* s : src) in.gen_graphs.push_back(s ? &records.records[k++].graph : nullptr);
    if (k == 0)
      throw InputError(SourceLoc{real_spec.path, 0, 0, "--graphs"},
                       "expected real rooms whose uid is the source uid of a generated room (\"<uid>" + sep +
                           "<k>\"), found none");
    in.graphs_source = "the real rooms of " + real_spec.text();
  } else if (!graphs.empty() && extractor) {
    records = relation::read_relation_records(graphs, extractor->rules());
    for (const auto& r : records.records) by_uid[r.graph.room_uid] = &r.graph;
    long matched = 0;
    for (const auto& r : gen.rooms) {
      auto it = by_uid.find(r.uid);
      if (it == by_uid.end()) it = by_uid.find(eval::source_uid(r.uid, sep));
      in.gen_graphs.push_back(it == by_uid.end() ? nullptr : it->second);
      matched += it != by_uid.end();
    }
    if (!matched)
      throw InputError(SourceLoc{graphs, 0, 0, "--graphs"},
                       "expected graphs for the generated rooms (by uid or source uid), found none of their uids");
    in.graphs_source = graphs;
  }
}

// The flags of `caslayout eval`.
struct EvalFlags {
  std::string real_text, gen_text, metrics_text = "all", json_path, room_type, graphs, rel_config;
  std::string sep = "#", models_csv, categories_csv;
  int seed = 1, sca_seeds = 10, sca_epochs = 20, kid_subsets = 100, fd_dims = 64;
  bool no_reference = false, quiet = false;
};

void add_eval_flags(ArgParser& p, EvalFlags& f) {
  p.option("--real", &f.real_text, "PATH[:SPLITS]",
           "real rooms: an ATISS tree, room folder or canonical JSON; splits joined by '+', e.g. DIR:train+test");
  p.option("--gen", &f.gen_text, "PATH[:SPLITS]", "generated rooms (same forms); a real split gives the real-vs-real floor");
  p.option("--metrics", &f.metrics_text, "LIST",
           "comma-separated: tkl, iou, out, walk, contact, openings, relations, diversity, fd, kid, sca, or all");
  p.option("--json", &f.json_path, "FILE", "write every number and its configuration here (atomically)");
  p.option("--room-type", &f.room_type, "TYPE", "bedroom, livingroom or diningroom (default: detected)");
  p.option("--graphs", &f.graphs, "FILE|real|self",
           "input relation graphs of the generated rooms (a caslayout-relations file, matched by uid or by the "
           "source uid before --sample-sep), \"real\" for the graphs of the real rooms the samples came from (by source "
           "uid), or \"self\" to score rooms against their own extraction");
  p.option("--relations-config", &f.rel_config, "FILE", "relation extractor config (default: configs/relations/<type>.json)");
  p.option("--models-csv", &f.models_csv, "FILE", "raw 3D-FRONT houses: the 3D-FUTURE Models.csv");
  p.option("--categories-csv", &f.categories_csv, "FILE", "raw 3D-FRONT houses: ModelCategoryMapping.csv");
  p.option("--sample-sep", &f.sep, "TEXT", "generated uids \"<source uid><TEXT><k>\" are samples of one room");
  p.option("--seed", &f.seed, "N", "seed of KID's subsets");
  p.option("--sca-seeds", &f.sca_seeds, "N", "classifier seeds for SCA (each re-initialised)");
  p.option("--sca-epochs", &f.sca_epochs, "N", "SCA training epochs (evaluated every 5)");
  p.option("--kid-subsets", &f.kid_subsets, "N", "KID subsets");
  p.option("--fd-dims", &f.fd_dims, "N", "PCA dimensions for FD_occ, fitted on the real features");
  p.flag("--no-reference", &f.no_reference, "skip the per-layout metrics of the real set (the reference column)");
  p.flag("--quiet", &f.quiet, "no progress lines on stderr");
  p.epilog(
      "Examples:\n"
      "  caslayout eval --real data/bedroom:train --gen data/bedroom:test --graphs self   # real-vs-real floor\n"
      "  caslayout eval --real data/bedroom:train+test --gen out/samples --json metrics.json\n"
      "Metrics marked * are substitutes without pretrained weights (FD/KID on occupancy features, SCA with a\n"
      "small classifier trained here); compare them only with numbers from this tool. docs/eval.md has details.");
}

void check_eval_flags(const EvalFlags& f) {
  if (f.real_text.empty()) throw UsageError("eval: --real is required");
  if (f.gen_text.empty()) throw UsageError("eval: --gen is required");
  auto positive = [](int v, const char* flag) {
    if (v < 1) throw UsageError(std::string("eval: ") + flag + " expects a positive number, found " + std::to_string(v));
  };
  positive(f.sca_seeds, "--sca-seeds");
  positive(f.sca_epochs, "--sca-epochs");
  positive(f.kid_subsets, "--kid-subsets");
  positive(f.fd_dims, "--fd-dims");
  if (f.seed < 0) throw UsageError("eval: --seed expects a number >= 0, found " + std::to_string(f.seed));

  if (!f.json_path.empty()) {
    // Fail before the work, not after it, when the report cannot be written.
    fs::path dir = fs::path(f.json_path).parent_path();
    std::error_code ec;
    if (!dir.empty() && !fs::is_directory(dir, ec))
      throw UsageError("eval: --json " + f.json_path + ": folder " + dir.string() + " does not exist");
  }
}

// Seeds, sizes and the layout of the report, as the flags say.
void set_eval_numbers(const EvalFlags& f, eval::EvalConfig* cfg) {
  cfg->seed = uint64_t(f.seed);
  cfg->sca.seeds = f.sca_seeds;
  cfg->sca.epochs = f.sca_epochs;
  cfg->kid_subsets = f.kid_subsets;
  cfg->fd_dims = f.fd_dims;
  cfg->sample_separator = f.sep;
  cfg->reference_column = !f.no_reference;
}

// With several real splits including test, FD/KID/TKL are also given against the
// test split alone (docs/design/metrics.md §11): its rooms, else none.
std::vector<data::Room> test_split_rooms(const eval::RoomSetSpec& real_spec, const eval::RoomSet& real) {
  std::vector<data::Room> real_test;
  if (real_spec.splits.size() > 1 &&
      std::find(real_spec.splits.begin(), real_spec.splits.end(), "test") != real_spec.splits.end())
    for (const auto& r : real.rooms)
      if (r.split == "test") real_test.push_back(r);
  return real_test;
}

int run_eval(const std::vector<std::string>& args) {
  EvalFlags f;
  ArgParser p("eval", "Metrics of generated rooms against real rooms (docs/design/metrics.md), as a table and metrics.json.");
  add_eval_flags(p, f);
  if (!p.parse(args)) return 0;
  check_eval_flags(f);
  eval::EvalConfig cfg;
  cfg.metrics = eval::parse_metric_list(f.metrics_text);
  if (!f.room_type.empty()) f.room_type = data::canonical_room_type(f.room_type);
  auto progress = [&](const std::string& s) {
    if (!f.quiet) std::cerr << s << std::endl;
  };

  eval::RoomSetSpec real_spec = eval::parse_room_set(f.real_text, "--real");
  eval::RoomSetSpec gen_spec = eval::parse_room_set(f.gen_text, "--gen");
  progress("eval: loading real rooms from " + real_spec.text());
  data::LoadOptions load;
  load.room_type = f.room_type;
  load.progress = !f.quiet;
  load.models_csv = f.models_csv;
  load.categories_csv = f.categories_csv;
  eval::RoomSet real = eval::load_room_set(real_spec, load, "--real");
  if (f.room_type.empty()) f.room_type = real.room_type;
  if (f.room_type.empty()) throw UsageError("eval: cannot tell the room type of " + real_spec.text() + "; give --room-type");
  progress("eval: loading generated rooms from " + gen_spec.text());
  load.room_type = f.room_type;
  eval::RoomSet gen = eval::load_room_set(gen_spec, load, "--gen");
  progress("eval: " + std::to_string(real.rooms.size()) + " real and " + std::to_string(gen.rooms.size()) + " generated " +
           f.room_type + " rooms");

  const std::vector<data::Room> real_test = test_split_rooms(real_spec, real);

  const data::Vocab& vocab = data::builtin_vocab(f.room_type);
  eval::EvalInputs in;
  in.real = &real.rooms;
  in.gen = &gen.rooms;
  in.vocab = &vocab;
  in.real_source = real_spec.text();
  in.gen_source = gen_spec.text();
  if (!real_test.empty()) in.real_test = &real_test;

  // The relation extractor, only when compliance is asked for.
  std::unique_ptr<relation::RelationExtractor> extractor;
  relation::RelationRecordsFile records;
  std::map<std::string, const relation::RelationGraph*> by_uid;
  bool want_rel = std::find(cfg.metrics.begin(), cfg.metrics.end(), "relations") != cfg.metrics.end();
  if (want_rel) {
    std::string path;
    try {
      path = relation::find_relation_config(f.room_type, f.rel_config, config_search_dirs());
    } catch (const InputError& e) {
      // Asked for explicitly: fatal. Part of "all": the table says why it is missing.
      if (!f.rel_config.empty() || f.metrics_text != "all") throw;
      progress(std::string("eval: warning: no relation config, compliance skipped: ") + e.what());
    }
    if (!path.empty()) extractor = std::make_unique<relation::RelationExtractor>(relation::load_relation_config(path));
    in.extractor = extractor.get();
    attach_input_graphs(f.graphs, f.sep, real, gen, real_spec, extractor.get(), &records, &by_uid, &in);
  } else if (!f.graphs.empty()) {
    progress("eval: warning: --graphs ignored, relations not in --metrics");
  }

  set_eval_numbers(f, &cfg);
  cfg.log = progress;

  eval::EvalReport rep = eval::evaluate(in, cfg);
  std::cout << "generated: " << gen_spec.text() << " (" << gen.rooms.size() << " rooms)\n"
            << "real:      " << real_spec.text() << " (" << real.rooms.size() << " rooms)\n\n"
            << eval::format_report(rep, "generated", f.no_reference ? "-" : "real");
  if (!f.json_path.empty()) {
    rep.json["command"] = args;
    write_json_atomic(f.json_path, rep.json);
    progress("eval: wrote " + f.json_path);
  }
  return 0;
}

}  // namespace
CL_COMMAND("eval", "metrics of generated rooms against real rooms (TKL, IoU, R_out, R_walk, FD/KID/SCA substitutes ...)",
           run_eval);
}  // namespace caslayout::cli
