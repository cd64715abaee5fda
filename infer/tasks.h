#pragma once
// The applications of docs/design/cascade.md §9 as sample requests for the pipeline:
//   generate   floor plan (or none) -> S1..S4; nothing kept
//   rearrange  the room's objects with their classes and sizes kept exactly -> S3, S4
//   complete   the room's (first K) objects kept exactly; S1 adds objects; S3 guided by
//              the relation-CE gradient towards the kept objects' relations
//   graph      a relation graph: its objects (classes) kept, relation latents from the
//              VAE encoder of the graph; further objects added unless no_complete
//   edit       chosen attributes of chosen objects kept, the rest regenerated; the object
//              count is kept unless add_objects
// Sample uids are "<room uid>#<k>".
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "data/layout.h"
#include "diffusion/stage_spec.h"
#include "infer/scene_request.h"
#include "relation/extract.h"

namespace caslayout::infer {

enum class Task { Generate, Rearrange, Complete, Graph, Edit };
Task parse_task(const std::string& name);  // InputError listing the names
const char* task_name(Task t);

// The first stage a task runs (rearrangement starts at S3).
diffusion::StageId task_first_stage(Task t);

// edit: "SEL=ATTRS" with SEL an object index (0-based), a class name (every object of
// that class) or "all", and ATTRS a comma list of type, size, position, rotation,
// box (= position, rotation), all.
struct EditKeep {
  std::string selector;
  uint8_t bits = 0;
};
EditKeep parse_edit_keep(const std::string& text);  // InputError naming --keep

struct TaskInput {
  Task task = Task::Generate;
  std::vector<data::Room> rooms;  // one per floor plan; a single empty room with floor_plan false
  bool floor_plan = true;
  int samples_per_room = 1;
  int keep_objects = -1;  // complete: keep the first K objects of each room (-1 = all)
  // graph: one graph per room (graph_from_room) or one graph for every room.
  std::vector<std::shared_ptr<const relation::RelationGraph>> graphs;
  bool complete_graph = true;
  // graph with one graph per room taken from it: keep each graph object's size from
  // the room object it came from (S2 only adds feature codes), which measures the box
  // stage alone, as the sampled validator does.
  bool graph_room_sizes = false;
  std::vector<EditKeep> keeps;  // edit
  bool add_objects = false;     // edit
};

// Throws InputError (naming the room) for a task the room cannot serve: rearrange,
// complete or edit without objects, an edit selector that matches nothing.
std::vector<SceneRequest> make_requests(const TaskInput& in);

// Rooms whose elements (reduced to the models' m_max as in training, when floor_plan)
// plus objects fit the models' n_max slots, with their elements reduced; *skipped
// counts the others. generate needs no filter (its objects are not given).
std::vector<data::Room> rooms_that_fit(const std::vector<data::Room>& rooms, int n_max, int m_max, bool floor_plan,
                                       int* skipped);

// The sparse graph of each room, from the relation extractor (graph-conditioned
// evaluation on real rooms: the graph's objects are the room's, in its order).
std::vector<std::shared_ptr<const relation::RelationGraph>> graphs_from_rooms(
    const std::vector<data::Room>& rooms, const relation::RelationExtractor& extractor);

}  // namespace caslayout::infer
