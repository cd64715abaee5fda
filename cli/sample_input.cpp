#include "cli/sample_input.h"

#include <iostream>
#include <memory>

#include "core/error.h"
#include "infer/floor_plan_input.h"
#include "relation/graph_json.h"

namespace caslayout::cli {

namespace {

std::vector<data::Room> read_rooms(infer::Task task, const RequestFlags& f, const infer::ModelSet& models,
                                   bool floor_plan, const std::function<void(int)>& note_skipped) {
  std::vector<data::Room> rooms = infer::read_task_rooms(f.room, {models.room_type(), f.split, f.limit});
  if (task == infer::Task::Generate) return rooms;
  int skipped = 0;
  std::vector<data::Room> fit = infer::rooms_that_fit(rooms, models.n_max(), models.m_max(), floor_plan, &skipped);
  if (skipped && rooms.size() == 1)
    throw InputError(SourceLoc{f.room, 0, 0, "room " + rooms[0].uid},
                     std::to_string(rooms[0].objects.size()) + " objects do not fit the models' " +
                         std::to_string(models.n_max()) + " slots");
  if (skipped) note_skipped(skipped);
  return fit;
}

}  // namespace

infer::TaskInput task_input(infer::Task task, const RequestFlags& f, const infer::ModelSet& models,
                            const std::function<void(int skipped)>& note_skipped) {
  infer::TaskInput ti;
  ti.task = task;
  ti.floor_plan = !f.no_floor_plan;
  ti.samples_per_room = f.n;
  ti.keep_objects = f.keep_objects;
  ti.complete_graph = !f.no_complete;
  ti.graph_room_sizes = f.room_sizes;
  ti.add_objects = f.add;
  for (const auto& k : f.keeps) ti.keeps.push_back(infer::parse_edit_keep(k));
  ti.rooms = read_rooms(task, f, models, ti.floor_plan, note_skipped);
  return ti;
}

void read_graphs(const RequestFlags& f, const infer::ModelSet& models, const relation::RelationExtractor& extractor,
                 infer::TaskInput* ti) {
  if (f.graph_from_room) {
    ti->graphs = infer::graphs_from_rooms(ti->rooms, extractor);
    return;
  }
  relation::GraphJsonResult gr = relation::read_graph_json(f.graph, extractor.rules());
  for (const auto& w : gr.warnings) std::cerr << "warning: " << w << "\n";
  gr.graph.room_type = models.room_type();
  ti->graphs.push_back(std::make_shared<relation::RelationGraph>(std::move(gr.graph)));
}

}  // namespace caslayout::cli
