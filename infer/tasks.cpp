#include "infer/tasks.h"

#include <sstream>

#include "core/error.h"
#include "data/augment.h"
#include "relation/sparse.h"

namespace caslayout::infer {

Task parse_task(const std::string& name) {
  if (name == "generate") return Task::Generate;
  if (name == "rearrange") return Task::Rearrange;
  if (name == "complete") return Task::Complete;
  if (name == "graph") return Task::Graph;
  if (name == "edit") return Task::Edit;
  throw InputError(SourceLoc{"", 0, 0, "task"},
                   "unknown task \"" + name + "\" (expected generate, rearrange, complete, graph or edit)");
}

const char* task_name(Task t) {
  switch (t) {
    case Task::Generate: return "generate";
    case Task::Rearrange: return "rearrange";
    case Task::Complete: return "complete";
    case Task::Graph: return "graph";
    case Task::Edit: return "edit";
  }
  return "?";
}

diffusion::StageId task_first_stage(Task t) {
  return t == Task::Rearrange ? diffusion::StageId::RelationLatent : diffusion::StageId::Type;
}

EditKeep parse_edit_keep(const std::string& text) {
  auto bad = [&](const std::string& why) -> EditKeep {
    throw InputError(SourceLoc{"", 0, 0, "--keep"},
                     "\"" + text + "\": " + why +
                         " (expected SEL=ATTRS, SEL an object index, a class or all; ATTRS from type, size, position, "
                         "rotation, box, all; e.g. 0=size,position or double_bed=all)");
  };
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) return bad("missing '='");
  EditKeep k;
  k.selector = text.substr(0, eq);
  std::stringstream ss(text.substr(eq + 1));
  std::string a;
  while (std::getline(ss, a, ',')) {
    if (a == "type") k.bits |= kKeepType;
    else if (a == "size") k.bits |= kKeepSize;
    else if (a == "position") k.bits |= kKeepPosition;
    else if (a == "rotation") k.bits |= kKeepRotation;
    else if (a == "box") k.bits |= kKeepPosition | kKeepRotation;
    else if (a == "all") k.bits |= kKeepAll;
    else return bad("unknown attribute \"" + a + "\"");
  }
  if (!k.bits) return bad("no attribute");
  return k;
}

namespace {

[[noreturn]] void room_fail(const data::Room& r, const std::string& what) {
  throw InputError(SourceLoc{"", 0, 0, "room " + r.uid}, what);
}

bool selects(const EditKeep& k, size_t index, const data::Object& o) {
  if (k.selector == "all") return true;
  if (k.selector == o.label) return true;
  bool digits = !k.selector.empty() && k.selector.find_first_not_of("0123456789") == std::string::npos;
  return digits && k.selector.size() < 7 && std::stoul(k.selector) == index;
}

}  // namespace

std::vector<SceneRequest> make_requests(const TaskInput& in) {
  if (in.samples_per_room <= 0) throw InputError(SourceLoc{"", 0, 0, "--n"}, "expected a positive sample count");
  if (in.rooms.empty()) throw InputError(SourceLoc{"", 0, 0, "--room"}, "no rooms to sample");
  if (in.task == Task::Graph && in.graphs.size() != 1 && in.graphs.size() != in.rooms.size())
    throw InputError(SourceLoc{"", 0, 0, "--graph"}, "expected one graph, or one per room");
  for (const EditKeep& k : in.keeps) {
    bool hit = false;
    for (const auto& r : in.rooms)
      for (size_t i = 0; i < r.objects.size(); ++i) hit |= selects(k, i, r.objects[i]);
    if (!hit)
      throw InputError(SourceLoc{"", 0, 0, "--keep"}, "\"" + k.selector + "\" selects no object of the input rooms");
  }
  std::vector<SceneRequest> out;
  for (size_t ri = 0; ri < in.rooms.size(); ++ri) {
    const data::Room& room = in.rooms[ri];
    SceneRequest base;
    base.room = room;
    base.room.objects.clear();
    base.floor_plan = in.floor_plan;
    switch (in.task) {
      case Task::Generate:
        base.add_objects = true;
        break;
      case Task::Rearrange:
        if (room.objects.empty()) room_fail(room, "rearrange needs a room with objects (their classes and sizes are kept)");
        for (const auto& o : room.objects) base.objects.push_back({o, static_cast<uint8_t>(kKeepType | kKeepSize)});
        base.add_objects = false;
        break;
      case Task::Complete: {
        size_t k = in.keep_objects < 0 ? room.objects.size()
                                       : std::min(room.objects.size(), static_cast<size_t>(in.keep_objects));
        if (k == 0 && in.keep_objects != 0) room_fail(room, "complete needs a room with objects to keep");
        for (size_t i = 0; i < k; ++i) base.objects.push_back({room.objects[i], kKeepAll});
        base.add_objects = true;
        base.guide_relations = true;
        break;
      }
      case Task::Graph: {
        base.graph = in.graphs.size() == 1 ? in.graphs[0] : in.graphs[ri];
        for (const auto& nd : base.graph->nodes) {
          if (nd.kind != relation::NodeKind::Furniture) continue;
          if (in.graph_room_sizes) {
            if (nd.source < 0 || nd.source >= static_cast<int>(room.objects.size()) ||
                room.objects[nd.source].label != nd.label)
              room_fail(room, "graph node \"" + nd.id + "\" is not an object of this room (room sizes need the room's own graph)");
            base.objects.push_back({room.objects[nd.source], static_cast<uint8_t>(kKeepType | kKeepSize)});
            continue;
          }
          data::Object o;
          o.label = nd.label;
          base.objects.push_back({o, kKeepType});
        }
        base.add_objects = in.complete_graph;
        break;
      }
      case Task::Edit:
        if (room.objects.empty()) room_fail(room, "edit needs a room with objects");
        for (size_t i = 0; i < room.objects.size(); ++i) {
          uint8_t bits = 0;
          for (const EditKeep& k : in.keeps)
            if (selects(k, i, room.objects[i])) bits |= k.bits;
          base.objects.push_back({room.objects[i], bits});
        }
        base.add_objects = in.add_objects;
        break;
    }
    const std::string uid = in.floor_plan ? room.uid : (room.uid.empty() ? "no_floor_plan" : room.uid);
    for (int k = 0; k < in.samples_per_room; ++k) {
      SceneRequest r = base;
      r.uid = uid + "#" + std::to_string(k);
      out.push_back(std::move(r));
    }
  }
  return out;
}

std::vector<data::Room> rooms_that_fit(const std::vector<data::Room>& rooms, int n_max, int m_max, bool floor_plan,
                                       int* skipped) {
  std::vector<data::Room> fit;
  *skipped = 0;
  for (const auto& r : rooms) {
    data::Room t = r;
    if (floor_plan) data::reduce_elements(t, m_max);
    const int m = floor_plan ? static_cast<int>(t.elements.size()) : 0;
    if (m + static_cast<int>(r.objects.size()) > n_max) {
      ++*skipped;
      continue;
    }
    fit.push_back(floor_plan ? t : r);
  }
  return fit;
}

std::vector<std::shared_ptr<const relation::RelationGraph>> graphs_from_rooms(
    const std::vector<data::Room>& rooms, const relation::RelationExtractor& extractor) {
  std::vector<std::shared_ptr<const relation::RelationGraph>> out;
  for (const auto& r : rooms)
    out.push_back(std::make_shared<relation::RelationGraph>(extractor.extract(r, relation::GraphKind::Sparse)));
  return out;
}

}  // namespace caslayout::infer
