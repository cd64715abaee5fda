// caslayout sample check: the invariants of infer/sample_check.h on the JSON samples a
// `caslayout sample <task>` run wrote. It takes the run's own flags (task, models,
// rooms, split, limit, n, keeps), rebuilds the run's requests with the same code and
// compares every sample file against them and against the input rooms.
// Exit 0 when everything holds, 1 on any violation (each one printed), 2 on bad input.
#include <algorithm>
#include <filesystem>
#include <iostream>

#include "cli/args.h"
#include "cli/command.h"
#include "cli/config_search.h"
#include "cli/json_out.h"
#include "cli/sample_input.h"
#include "core/error.h"
#include "data/room_json.h"
#include "infer/model_set.h"
#include "infer/sample_check.h"
#include "infer/tasks.h"
#include "relation/relation_config.h"

namespace caslayout::cli {
namespace {

namespace fs = std::filesystem;
using infer::Task;

// Every *.json of the folder is a sample; one that does not read is a violation
// (a NaN is written as null and fails here, as does an unknown class). Returns those.
std::vector<std::string> read_samples(const std::string& samples, const data::Vocab& vocab,
                                      std::vector<data::Room>* out) {
  std::vector<std::string> unreadable;
  if (!fs::is_directory(samples)) throw InputError(SourceLoc{samples, 0, 0, "--samples"}, "not a directory");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(samples))
    if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    try {
      std::vector<data::Room> rooms = data::read_rooms_file(f.string(), &vocab);
      for (auto& r : rooms) out->push_back(std::move(r));
    } catch (const InputError& e) {
      unreadable.push_back(f.string() + ": does not read as a room: " + e.what());
    }
  }
  return unreadable;
}

void print_report(Task task, const infer::SampleCheckReport& rep, int max_print, bool quiet) {
  const size_t shown = std::min(rep.violations.size(), static_cast<size_t>(std::max(0, max_print)));
  if (!quiet)
    for (size_t i = 0; i < shown; ++i) std::cerr << "violation: " << rep.violations[i] << "\n";
  if (shown < rep.violations.size()) std::cerr << "... " << rep.violations.size() - shown << " more\n";
  std::cout << "sample check " << infer::task_name(task) << ": " << rep.samples << " samples, " << rep.objects
            << " objects, " << rep.kept_values << " kept attributes compared: "
            << (rep.ok() ? std::string("all invariants hold")
                         : std::to_string(rep.violations.size()) + " violations")
            << "\n";
}

int run_check(const std::vector<std::string>& args) {
  ArgParser p("sample check",
              "Check the samples a `caslayout sample <task>` run wrote (canonical room JSON, --format room): at most "
              "n_max nodes, known classes, finite boxes, unchanged floor plans and elements; every kept attribute "
              "bit for bit (rearrange: the (class, size) multiset; complete: the given objects; graph: the graph's "
              "classes; edit: the --keep attributes) and the object count where it is fixed. Give the run's own "
              "flags. Exit 1 on any violation, each printed.");
  std::string task_name, samples, models, json;
  int max_print = 20;
  bool quiet = false;
  RequestFlags rf;  // the run's
  p.option("--task", &task_name, "TASK", "the run's task: generate, rearrange, complete, graph or edit");
  p.option("--samples", &samples, "DIR", "the run's --out folder (its *.json sample files)");
  p.option("--models", &models, "DIR", "the run's model set");
  p.option("--room", &rf.room, "PATH", "the run's --room");
  p.option("--split", &rf.split, "SPLIT", "the run's --split");
  p.option("--limit", &rf.limit, "N", "the run's --limit");
  p.option("--n", &rf.n, "N", "the run's samples per room");
  p.flag("--no-floor-plan", &rf.no_floor_plan, "the run had --no-floor-plan");
  p.option("--keep-objects", &rf.keep_objects, "K", "complete: the run's --keep-objects");
  p.option("--keep", &rf.keeps, "SEL=ATTRS", "edit: the run's --keep (repeatable)");
  p.flag("--add", &rf.add, "edit: the run had --add");
  p.option("--graph", &rf.graph, "FILE", "graph: the run's --graph");
  p.flag("--graph-from-room", &rf.graph_from_room, "graph: the run had --graph-from-room");
  p.flag("--no-complete", &rf.no_complete, "graph: the run had --no-complete");
  p.flag("--room-sizes", &rf.room_sizes, "graph: the run had --room-sizes");
  p.option("--relations", &rf.relations, "FILE", "graph: the run's --relations");
  p.option("--json", &json, "FILE", "also write the counts and violations as JSON");
  p.option("--max-print", &max_print, "N", "print at most N violations (all go to --json)");
  p.flag("--quiet", &quiet, "print the summary line only");
  p.epilog(
      "Example:\n  caslayout sample rearrange --models models/bedroom --room samples/ssr3dfront/bedroom --split test "
      "--n 2 --out out/r\n  caslayout sample check --task rearrange --models models/bedroom --room "
      "samples/ssr3dfront/bedroom --split test --n 2 --samples out/r\nscripts/coverage_run.sh runs it on every task "
      "and sampler (docs/inference.md).");
  if (!p.parse(args)) return 0;
  if (task_name.empty()) throw UsageError("--task TASK is required");
  if (samples.empty()) throw UsageError("--samples DIR is required");
  if (models.empty()) throw UsageError("--models DIR is required");
  if (rf.room.empty() && !rf.no_floor_plan) throw UsageError("--room PATH is required (or --no-floor-plan)");
  if (rf.n <= 0) throw UsageError("--n expects a positive number of samples");
  Task task;
  try {
    task = infer::parse_task(task_name);
  } catch (const InputError& e) {
    throw UsageError(std::string("--task: ") + e.what());
  }
  if (task == Task::Graph && rf.graph.empty() == !rf.graph_from_room)
    throw UsageError("graph: give exactly one of --graph FILE and --graph-from-room, as the run did");
  if (task == Task::Graph && rf.room_sizes && !rf.graph_from_room)
    throw UsageError("graph: --room-sizes needs --graph-from-room, as the run did");

  // Only the headers matter here (vocabulary, slots); the networks are not run.
  const std::unique_ptr<infer::ModelSet> ms = infer::ModelSet::load(models, infer::LoadModelsOptions{});
  infer::TaskInput ti = task_input(task, rf, *ms, [quiet](int skipped) {
    if (!quiet) std::cerr << "sample check: " << skipped << " rooms skipped (as the run skipped them)\n";
  });
  if (task == Task::Graph) {
    const relation::RelationExtractor extractor(
        relation::resolve_relation_config(ms->room_type(), rf.relations, config_search_dirs()));
    read_graphs(rf, *ms, extractor, &ti);
  }
  infer::SampleCheckInput in;
  in.task = task;
  in.vocab = &ms->vocab();
  in.n_max = ms->n_max();
  in.m_max = ms->m_max();
  in.keep_objects = rf.keep_objects;
  in.requests = infer::make_requests(ti);
  in.inputs = ti.rooms;
  const std::vector<std::string> unreadable = read_samples(samples, ms->vocab(), &in.samples);
  infer::SampleCheckReport rep = infer::check_samples(in);
  rep.violations.insert(rep.violations.begin(), unreadable.begin(), unreadable.end());
  print_report(task, rep, max_print, quiet);
  if (!json.empty())
    write_json_atomic(json, nlohmann::json{{"task", infer::task_name(task)},
                                           {"samples", rep.samples},
                                           {"objects", rep.objects},
                                           {"kept_values", rep.kept_values},
                                           {"requests", in.requests.size()},
                                           {"violations", rep.violations},
                                           {"ok", rep.ok()}});
  return rep.ok() ? 0 : 1;
}

}  // namespace

CL_COMMAND("sample check", "check sampled rooms against their task's invariants (kept attributes, n_max, classes)",
           run_check);

}  // namespace caslayout::cli
