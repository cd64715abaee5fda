#pragma once
// The flags of a sampling run that decide its requests, and the task input built
// from them: `caslayout sample <task>` samples it; `caslayout sample check` rebuilds
// it from the run's own flags to hold the samples against (so both read the flags
// with the same code).
#include <functional>
#include <string>
#include <vector>

#include "infer/model_set.h"
#include "infer/tasks.h"
#include "relation/extract.h"

namespace caslayout::cli {

struct RequestFlags {
  std::string room, split, graph, relations;
  int limit = 0, n = 1, keep_objects = -1;
  bool no_floor_plan = false, graph_from_room = false, room_sizes = false, no_complete = false, add = false;
  std::vector<std::string> keeps;
};

// The task input with its rooms: those of --room (or the one --no-floor-plan room),
// and for every task but generate only the rooms the slots hold. A single room that
// does not fit is bad input; with several, note_skipped(count) is told of the others.
infer::TaskInput task_input(infer::Task task, const RequestFlags& f, const infer::ModelSet& models,
                            const std::function<void(int skipped)>& note_skipped);

// The graphs of a graph task: each room's own (--graph-from-room) or the one --graph file.
void read_graphs(const RequestFlags& f, const infer::ModelSet& models, const relation::RelationExtractor& extractor,
                 infer::TaskInput* ti);

}  // namespace caslayout::cli
