#include "serve/service.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <new>
#include <sstream>
#include <streambuf>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "data/file_util.h"
#include "data/image_io.h"
#include "data/json_cursor.h"
#include "data/render.h"
#include "data/room_json.h"
#include "data/room_loader.h"
#include "data/vocab.h"
#include "data/zip_archive.h"
#include "diffusion/sampler_config.h"
#include "diffusion/sampler_spec.h"
#include "infer/floor_plan_input.h"
#include "infer/mesh_export.h"
#include "infer/model_set.h"
#include "infer/pipeline.h"
#include "infer/tasks.h"
#include "relation/compliance.h"
#include "relation/graph_json.h"
#include "relation/relation_config.h"
#include "relation/sparse.h"

namespace caslayout::serve {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;
using diffusion::StageId;
using infer::Task;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Request fields are named "request: /field" in messages, as a file and JSON pointer
// would be.
const char* kRequest = "request";

[[noreturn]] void fail_field(const std::string& field, const std::string& what) {
  throw InputError(SourceLoc{kRequest, 0, 0, field}, what);
}

// Letters, digits, '.', '_' and '-': ids that go into URLs and file names unquoted.
std::string safe_id(const std::string& s) {
  std::string out;
  for (char c : s) {
    bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
              c == '-';
    out += ok ? c : '_';
  }
  if (out.empty() || out[0] == '.') out = "room_" + out;
  return out;
}

// The single-room form of the canonical room JSON (what `sample` writes per sample).
json room_doc(const data::Room& r) {
  json j = json::object();
  j["format"] = "caslayout-room";
  j["version"] = data::kRoomJsonVersion;
  const json body = data::room_to_json(r);
  for (const auto& [k, v] : body.items()) j[k] = v;
  return j;
}

bool is_model_set_dir(const fs::path& p) {
  for (const char* s : {"type", "property", "relation_latent", "cotrain", "box"})
    if (fs::is_directory(p / s)) return true;
  return false;
}

struct ModelEntry {
  std::string name;
  std::unique_ptr<infer::ModelSet> set;
  std::unique_ptr<relation::RelationExtractor> extractor;  // null when no relation config was found
  std::string extractor_error;
};

struct FloorPlan {
  std::string id, source;
  data::Room room;
};

// Collects the pipeline's progress lines ("sample: batch 2/4 ...").
class LineBuf : public std::streambuf {
 public:
  explicit LineBuf(std::function<void(const std::string&)> on_line) : on_line_(std::move(on_line)) {}

 protected:
  int overflow(int c) override {
    if (c == traits_type::eof()) return 0;
    if (c == '\n') {
      on_line_(cur_);
      cur_.clear();
    } else {
      cur_ += static_cast<char>(c);
    }
    return c;
  }

 private:
  std::function<void(const std::string&)> on_line_;
  std::string cur_;
};

// Everything a sampling request needs, read and checked before it queues.
struct Prepared {
  const ModelEntry* m = nullptr;
  Task task = Task::Generate;
  infer::PipelineOptions po;
  infer::TaskInput ti;
  std::vector<infer::SceneRequest> requests;
  std::vector<std::string> warnings;
  int seed = 0;
};

// Request bodies and uploaded JSON nest at most this deep: the JSON readers and
// writers recurse, so a body of 10^5 brackets would overflow a thread's stack.
constexpr int kMaxJsonDepth = 64;

// Throws InputError when text (JSON, possibly malformed) nests brackets deeper than
// kMaxJsonDepth, counting outside strings.
void check_json_depth(const std::string& text, const std::string& source) {
  int depth = 0;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (in_string) {
      if (ch == '\\') ++i;
      else if (ch == '"') in_string = false;
    } else if (ch == '"') {
      in_string = true;
    } else if (ch == '[' || ch == '{') {
      if (++depth > kMaxJsonDepth)
        throw InputError(SourceLoc{source, 0, 0, ""}, "JSON nested deeper than " + std::to_string(kMaxJsonDepth) +
                                                          " levels (at byte " + std::to_string(i) + ")");
    } else if (ch == ']' || ch == '}') {
      --depth;
    }
  }
}

data::JsonCursor parse_request(const std::string& body) {
  check_json_depth(body, kRequest);
  return data::JsonCursor::parse(body, kRequest);
}

int get_int(const data::JsonCursor& c, const std::string& key, int dflt) {
  if (!c.has(key)) return dflt;
  int64_t v = c.at(key).as_int();
  if (v < INT32_MIN || v > INT32_MAX) c.at(key).fail("expected a 32-bit integer");
  return static_cast<int>(v);
}
bool get_bool(const data::JsonCursor& c, const std::string& key, bool dflt) {
  return c.has(key) ? c.at(key).as_bool() : dflt;
}

}  // namespace

struct Service::Impl {
  ServiceOptions opt;
  std::vector<std::unique_ptr<ModelEntry>> models;
  std::vector<std::string> room_sources;  // description lines
  mutable std::mutex mu;                  // rooms (uploads), progress, counters
  std::vector<FloorPlan> rooms;
  int upload_count = 0;
  fs::path upload_root;
  bool own_upload_root = false;

  // Sampling: one pipeline at a time; `waiting` requests queue for run_mu.
  std::mutex run_mu;
  int waiting = 0;
  bool running = false;
  std::string run_task, run_models, run_line;
  int run_scenes = 0;
  Clock::time_point run_start;
  int64_t completed = 0;
  double last_ms = 0;
  // Pipeline ms per (scene x sampler step) of the last run, per model set: the estimate
  // /api/progress gives for the running request (0 = none yet).
  std::map<std::string, double> ms_per_scene_step;
  double run_estimate_ms = 0;

  const ModelEntry& find_models(const std::string& name, const std::string& field) const {
    if (name.empty()) {
      if (models.size() == 1) return *models[0];
      std::string names;
      for (const auto& m : models) names += (names.empty() ? "" : ", ") + m->name;
      fail_field(field, "expected a model set name (one of " + names + ")");
    }
    for (const auto& m : models)
      if (m->name == name) return *m;
    std::string names;
    for (const auto& m : models) names += (names.empty() ? "" : ", ") + m->name;
    fail_field(field, "no model set named \"" + name + "\" (this server has " + names + ")");
  }

  void add_room(data::Room r, const std::string& source, const std::string& prefix,
                std::vector<std::string>* ids) {
    std::string base = prefix + safe_id(r.uid);
    std::string id = base;
    for (int k = 1;; ++k) {
      bool used = false;
      for (const auto& fp : rooms) used = used || fp.id == id;
      if (!used) break;
      id = base + "-" + std::to_string(k);
    }
    if (ids) ids->push_back(id);
    rooms.push_back(FloorPlan{id, source, std::move(r)});
  }

  // A --rooms path: a floor-plan file, anything data::load_rooms reads, or a folder
  // whose sub-folders are such (samples/ssr3dfront holds one tree per room type).
  void load_room_source(const std::string& path) {
    const std::string default_type = models.empty() ? "bedroom" : models[0]->set->room_type();
    std::vector<data::Room> found;
    if (infer::is_floor_plan_file(path)) {
      found.push_back(infer::read_floor_plan(path, default_type));
    } else {
      if (!data::path_exists(path))
        throw InputError(SourceLoc{path, 0, 0, "--rooms"},
                         "no such file or folder (expected a floor plan, a room JSON or an ATISS room folder or tree)");
      bool detected = true;
      try {
        data::detect_room_format(path);
      } catch (const InputError&) {
        if (!data::is_directory(path)) throw;
        detected = false;
      }
      if (!detected) {
        int subs = 0;
        for (const auto& name : data::list_directory(path)) {
          const std::string sub = data::join_path(path, name);
          if (!data::is_directory(sub)) continue;
          try {
            data::detect_room_format(sub);
          } catch (const InputError&) {
            continue;
          }
          load_room_source(sub);
          ++subs;
        }
        if (subs == 0) data::detect_room_format(path);  // throws the loader's message
        return;
      }
      data::LoadOptions lo;
      lo.split = opt.split;
      found = data::load_rooms(path, lo);
    }
    if (opt.rooms_limit > 0 && static_cast<int>(found.size()) > opt.rooms_limit)
      found.resize(static_cast<size_t>(opt.rooms_limit));
    std::lock_guard<std::mutex> lock(mu);
    for (auto& r : found) add_room(std::move(r), path, "", nullptr);
    room_sources.push_back(path + ": " + std::to_string(found.size()) + " rooms");
  }

  // request.room: an id of a loaded floor plan or upload, or a room JSON object (the
  // single-room form of docs/data.md), read with the models' vocabulary.
  data::Room read_room(const data::JsonCursor& c, const ModelEntry& m) const {
    data::Room r;
    if (c.is_string()) {
      const std::string id = c.as_string();
      std::lock_guard<std::mutex> lock(mu);
      const FloorPlan* fp = nullptr;
      for (const auto& x : rooms)
        if (x.id == id) fp = &x;
      if (!fp)
        c.fail("no floor plan with id \"" + id +
               "\" (GET /api/rooms lists them; a request names rooms by id, never by path)");
      r = fp->room;
    } else if (c.is_object()) {
      json j = c.raw();
      if (!j.contains("format")) j["format"] = "caslayout-room";
      if (!j.contains("version")) j["version"] = data::kRoomJsonVersion;
      if (!j.contains("uid")) j["uid"] = "request";
      if (!j.contains("room_type")) j["room_type"] = m.set->room_type();
      std::vector<data::Room> rs = data::parse_rooms_text(j.dump(), std::string(kRequest) + " " + c.pointer(),
                                                          &m.set->vocab());
      if (rs.size() != 1) c.fail("expected one room");
      r = std::move(rs[0]);
    } else {
      c.fail("expected a floor-plan id (a string) or a room JSON object");
    }
    if (r.room_type.empty()) r.room_type = m.set->room_type();
    if (r.room_type != m.set->room_type())
      c.fail("a " + r.room_type + " cannot be sampled with " + m.set->room_type() + " models (\"" + m.name + "\")");
    return r;
  }

  const relation::RelationExtractor& extractor(const ModelEntry& m) const {
    if (!m.extractor)
      throw InputError(SourceLoc{"", 0, 0, "relations"}, "model set \"" + m.name + "\": " + m.extractor_error);
    return *m.extractor;
  }

  Prepared prepare(const std::string& body) const {
    data::JsonCursor c = parse_request(body);
    if (!c.is_object()) c.fail("expected a JSON object (docs/serve.md, POST /api/sample)");
    c.reject_unknown_keys({"task", "models", "room", "no_floor_plan", "n", "sampler", "steps", "box_sampler",
                           "seed", "batch", "keep_objects", "guidance", "graph", "graph_from_room", "no_complete",
                           "refine_steps", "refine_restarts", "no_symmetry_ties", "keep", "add", "layout_guidance",
                           "no_clip", "first_stage", "last_stage", "project_latents"});
    Prepared p;
    if (!c.has("task")) fail_field("/task", "required: generate, rearrange, complete, graph or edit");
    try {
      p.task = infer::parse_task(c.at("task").as_string());
    } catch (const InputError& e) {
      c.at("task").fail(e.what());
    }
    const Task task = p.task;
    p.m = &find_models(c.get_string("models", ""), "/models");
    const ModelEntry& m = *p.m;

    const int n = get_int(c, "n", 1);
    const int steps = get_int(c, "steps", 0);
    p.seed = get_int(c, "seed", 0);
    const int batch = get_int(c, "batch", opt.batch);
    const bool no_floor_plan = get_bool(c, "no_floor_plan", false);
    if (n <= 0) fail_field("/n", "expected a positive number of samples");
    if (n > opt.max_samples)
      fail_field("/n", "at most " + std::to_string(opt.max_samples) + " samples per request (serve --max-samples)");
    if (batch <= 0) fail_field("/batch", "expected a positive number");
    if (steps < 0 || steps > 1000) fail_field("/steps", "expected 1..1000 steps (or 0 for the preset's)");
    if (no_floor_plan && !(task == Task::Generate || task == Task::Graph || task == Task::Rearrange))
      fail_field("/no_floor_plan", std::string(infer::task_name(task)) + " needs a room");
    if (!c.has("room") && !no_floor_plan)
      fail_field("/room", std::string("required: a floor-plan id or a room JSON object") +
                              (task == Task::Generate || task == Task::Graph ? " (or \"no_floor_plan\": true)" : ""));
    const bool graph_from_room = get_bool(c, "graph_from_room", false);
    if (task == Task::Graph && c.has("graph") == graph_from_room)
      fail_field("/graph", "give exactly one of \"graph\" and \"graph_from_room\": true");
    if (task != Task::Graph && (c.has("graph") || graph_from_room))
      fail_field("/graph", "only the graph task reads a graph");
    if (task == Task::Edit && (!c.has("keep") || c.at("keep").size() == 0))
      fail_field("/keep", "edit needs at least one \"SEL=ATTRS\" (e.g. \"0=all\", \"double_bed=size\")");
    if (task != Task::Edit && c.has("keep")) fail_field("/keep", "only the edit task reads \"keep\"");

    diffusion::SamplerConfig sc;
    try {
      sc = diffusion::sampler_preset(c.get_string("sampler", "unipc"));
    } catch (const InputError& e) {
      fail_field("/sampler", e.what());
    }
    if (steps > 0) sc.num_steps = steps;

    infer::PipelineOptions& po = p.po;
    po.sampler = sc;
    if (c.has("box_sampler")) {
      try {
        po.box_sampler = diffusion::parse_sampler_spec(c.at("box_sampler").as_string(), "box_sampler");
      } catch (const InputError& e) {
        c.at("box_sampler").fail(e.what());
      }
    }
    po.seed = static_cast<uint64_t>(static_cast<uint32_t>(p.seed));
    po.batch = batch;
    po.clip_x0 = !get_bool(c, "no_clip", false);
    po.project_latents = get_bool(c, "project_latents", false);
    auto parse_stage = [&](const std::string& key, StageId dflt) {
      if (!c.has(key)) return dflt;
      const std::string s = c.at(key).as_string();
      for (StageId id : diffusion::all_stages())
        if (s == diffusion::stage_name(id)) return id;
      c.at(key).fail("unknown stage \"" + s + "\" (expected type, property, relation_latent or box)");
    };
    po.first = parse_stage("first_stage", infer::task_first_stage(task));
    po.last = parse_stage("last_stage", StageId::Box);
    if (static_cast<int>(po.first) > static_cast<int>(po.last))
      fail_field("/first_stage", "comes after last_stage");
    const double guidance = c.get_double("guidance", 1.0);
    if (!(guidance >= 0)) fail_field("/guidance", "expected a weight >= 0");
    po.guidance_weight = task == Task::Complete ? guidance : 0.0;
    const int refine_steps = get_int(c, "refine_steps", 40);
    const int refine_restarts = get_int(c, "refine_restarts", infer::RefineOptions{}.restarts);
    if (refine_steps < 0 || refine_steps > 10000)
      fail_field("/refine_steps", "expected a number of sweeps from 0 (off) to 10000, found " +
                                      std::to_string(refine_steps));
    if (refine_restarts < 1 || refine_restarts > 100)
      fail_field("/refine_restarts",
                 "expected a number of runs from 1 to 100, found " + std::to_string(refine_restarts));
    po.refine.steps = task == Task::Graph ? refine_steps : 0;
    po.refine.restarts = refine_restarts;
    po.symmetry_ties = task == Task::Graph && !get_bool(c, "no_symmetry_ties", false);
    po.layout_guidance = c.get_double("layout_guidance", 0.0);
    if (!(po.layout_guidance >= 0)) fail_field("/layout_guidance", "expected a weight >= 0");

    // The stages the run needs must be in the model set (the message names the file).
    for (StageId id : diffusion::all_stages())
      if (static_cast<int>(id) >= static_cast<int>(po.first) && static_cast<int>(id) <= static_cast<int>(po.last))
        (void)m.set->stage(id);
    if (task == Task::Graph || (task == Task::Complete && po.guidance_weight > 0)) (void)m.set->vae();

    infer::TaskInput& ti = p.ti;
    ti.task = task;
    ti.floor_plan = !no_floor_plan;
    ti.samples_per_room = n;
    ti.keep_objects = get_int(c, "keep_objects", -1);
    ti.complete_graph = !get_bool(c, "no_complete", false);
    ti.add_objects = get_bool(c, "add", false);
    if (c.has("keep")) {
      const data::JsonCursor k = c.at("keep");
      for (size_t i = 0; i < k.size(); ++i) {
        try {
          ti.keeps.push_back(infer::parse_edit_keep(k.at(i).as_string()));
        } catch (const InputError& e) {
          k.at(i).fail(e.what());
        }
      }
    }
    if (c.has("room") && !no_floor_plan) {
      ti.rooms.push_back(read_room(c.at("room"), m));
    } else {
      data::Room r;
      r.uid = "no_floor_plan";
      r.room_type = m.set->room_type();
      ti.rooms.push_back(r);
    }
    if (task != Task::Generate) {
      int skipped = 0;
      std::vector<data::Room> fit =
          infer::rooms_that_fit(ti.rooms, m.set->n_max(), m.set->m_max(), ti.floor_plan, &skipped);
      if (skipped)
        fail_field("/room", std::to_string(ti.rooms[0].objects.size()) + " objects do not fit the models' " +
                                std::to_string(m.set->n_max()) + " slots");
      ti.rooms = std::move(fit);
    }
    if (task == Task::Complete || task == Task::Graph) po.extractor = &extractor(m);
    if (task == Task::Graph) {
      if (graph_from_room) {
        ti.graphs = infer::graphs_from_rooms(ti.rooms, *po.extractor);
      } else {
        const data::JsonCursor g = c.at("graph");
        const std::string text = g.is_string() ? g.as_string() : g.raw().dump();
        relation::GraphJsonResult gr = relation::parse_graph_json(text, "request /graph", po.extractor->rules());
        p.warnings = gr.warnings;
        gr.graph.room_type = m.set->room_type();
        ti.graphs.push_back(std::make_shared<relation::RelationGraph>(std::move(gr.graph)));
      }
    }
    p.requests = infer::make_requests(ti);
    return p;
  }
};

Service::Service(const ServiceOptions& opt) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.opt = opt;
  if (opt.models.empty()) throw InputError(SourceLoc{"", 0, 0, "--models"}, "expected at least one model set");
  if (opt.max_upload_bytes == 0) throw InputError(SourceLoc{"", 0, 0, "--max-upload-mb"}, "expected a positive size");
  if (opt.queue_max < 0) throw InputError(SourceLoc{"", 0, 0, "--queue"}, "expected 0 or more");
  if (opt.batch <= 0) throw InputError(SourceLoc{"", 0, 0, "--batch"}, "expected a positive number");
  std::vector<std::string> dirs;
  for (const auto& d : opt.models) {
    if (!fs::is_directory(d))
      throw InputError(SourceLoc{d, 0, 0, "--models"}, "no such folder (expected a model set, e.g. models/bedroom)");
    if (is_model_set_dir(d)) {
      dirs.push_back(d);
      continue;
    }
    size_t before = dirs.size();
    for (const auto& name : data::list_directory(d))
      if (is_model_set_dir(fs::path(d) / name)) dirs.push_back((fs::path(d) / name).string());
    if (dirs.size() == before)
      throw InputError(SourceLoc{d, 0, 0, "--models"},
                       "neither a model set (type/, property/, relation_latent/, cotrain/) nor a folder of model sets");
  }
  for (const auto& d : dirs) {
    auto e = std::make_unique<ModelEntry>();
    e->set = infer::ModelSet::load(d);
    std::string name = data::base_name(d);
    for (int k = 2;; ++k) {
      bool used = false;
      for (const auto& m : s.models) used = used || m->name == name;
      if (!used) break;
      name = data::base_name(d) + "-" + std::to_string(k);
    }
    e->name = name;
    try {
      e->extractor = std::make_unique<relation::RelationExtractor>(
          relation::resolve_relation_config(e->set->room_type(), "", opt.config_dirs));
    } catch (const InputError& err) {
      e->extractor_error = err.what();
    }
    s.models.push_back(std::move(e));
  }
  for (const auto& r : opt.rooms) s.load_room_source(r);

  if (opt.upload_dir.empty()) {
    s.upload_root = fs::temp_directory_path() / ("caslayout-serve-" + std::to_string(::getpid()));
    s.own_upload_root = true;
  } else {
    s.upload_root = opt.upload_dir;
  }
  std::error_code ec;
  fs::create_directories(s.upload_root, ec);
  if (ec)
    throw InputError(SourceLoc{s.upload_root.string(), 0, 0, "--upload-dir"}, "cannot create it: " + ec.message());
}

Service::~Service() {
  if (impl_ && impl_->own_upload_root) {
    std::error_code ec;
    fs::remove_all(impl_->upload_root, ec);
  }
}

uint64_t Service::max_upload_bytes() const { return impl_->opt.max_upload_bytes; }

std::vector<std::string> Service::describe() const {
  std::vector<std::string> out;
  for (const auto& m : impl_->models) {
    std::string line = "models " + m->name + ": " + m->set->dir() + " (" + m->set->room_type() + ", " +
                       std::to_string(m->set->vocab().num_classes()) + " classes, " + std::to_string(m->set->n_max()) +
                       " slots)";
    if (!m->extractor) line += "; no relation config: " + m->extractor_error;
    out.push_back(line);
  }
  for (const auto& r : impl_->room_sources) out.push_back("rooms " + r);
  return out;
}

Reply Service::error(int status, const std::string& message) {
  json j = {{"error", message}};
  if (status == 503) j["busy"] = true;
  return Reply{status, j.dump(), "application/json", ""};
}

namespace {

Reply ok_json(const json& j) { return Reply{200, j.dump(), "application/json", ""}; }

// The CLI's mapping of errors: InputError = the user's (400), the rest a bug (500).
Reply guarded(const std::function<Reply()>& f) {
  try {
    return f();
  } catch (const InputError& e) {
    return Service::error(400, e.what());
  } catch (const InternalError& e) {
    return Service::error(500, std::string(e.what()) + " (a bug in caslayout; please report the request)");
  } catch (const std::bad_alloc&) {
    return Service::error(500, "out of memory");
  } catch (const std::exception& e) {
    return Service::error(500, std::string("internal error: ") + e.what());
  }
}

json room_summary(const FloorPlan& fp) {
  int walls = 0, doors = 0, windows = 0;
  for (const auto& e : fp.room.elements) {
    walls += e.kind == data::ElementKind::Wall;
    doors += e.kind == data::ElementKind::Door;
    windows += e.kind == data::ElementKind::Window;
  }
  return {{"id", fp.id},       {"uid", fp.room.uid},
          {"room_type", fp.room.room_type}, {"split", fp.room.split},
          {"source", fp.source}, {"objects", fp.room.objects.size()},
          {"walls", walls},     {"doors", doors},
          {"windows", windows}};
}

json graph_edges(const relation::RelationGraph& g, const std::vector<int>* got) {
  json edges = json::array();
  for (size_t k = 0; k < g.edges.size(); ++k) {
    const auto& e = g.edges[k];
    json je = {{"a", g.nodes[static_cast<size_t>(e.subj)].id},
               {"b", g.nodes[static_cast<size_t>(e.ref)].id},
               {"category", relation::category_name(e.cat)},
               {"value", relation::value_name(e.cat, e.sub)}};
    if (got && k < got->size()) {
      const int v = (*got)[k];
      je["got"] = v > 0 ? json(relation::value_name(e.cat, v)) : json("none");
      je["met"] = v == e.sub;
    }
    edges.push_back(je);
  }
  return edges;
}

json graph_nodes(const relation::RelationGraph& g) {
  json nodes = json::array();
  for (const auto& n : g.nodes)
    nodes.push_back({{"id", n.id}, {"label", n.label}, {"kind", relation::node_kind_name(n.kind)}, {"source", n.source}});
  return nodes;
}

json count_json(const relation::RowCount& rc) {
  return {{"satisfied", rc.satisfied},
          {"total", rc.total},
          {"rate", rc.total > 0 ? json(rc.rate()) : json(nullptr)}};
}

}  // namespace

Reply Service::health() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return ok_json({{"ok", true}, {"busy", impl_->running}, {"queued", impl_->waiting}});
}

Reply Service::models() const {
  return guarded([&] {
    json list = json::array();
    for (const auto& m : impl_->models) {
      const auto& v = m->set->vocab();
      json colors = json::array();
      for (int i = 0; i < v.num_classes(); ++i) {
        auto c = data::palette_color(i, v.num_classes());
        colors.push_back({c[0], c[1], c[2]});
      }
      json stages = json::array();
      for (StageId id : diffusion::all_stages())
        if (m->set->has(id)) stages.push_back(diffusion::stage_name(id));
      list.push_back({{"name", m->name},
                      {"dir", m->set->dir()},
                      {"room_type", m->set->room_type()},
                      {"classes", v.classes},
                      {"colors", colors},
                      {"n_max", m->set->n_max()},
                      {"max_furniture", m->set->max_furniture()},
                      {"m_max", m->set->m_max()},
                      {"stages", stages},
                      {"vae", m->set->has_vae()},
                      {"relations", m->extractor != nullptr}});
    }
    json samplers = diffusion::sampler_preset_names();
    return ok_json({{"models", list},
                    {"samplers", samplers},
                    {"tasks", {"generate", "rearrange", "complete", "graph", "edit"}},
                    {"element_colors",
                     {{"wall", {data::kWallColor[0], data::kWallColor[1], data::kWallColor[2]}},
                      {"door", {data::kDoorColor[0], data::kDoorColor[1], data::kDoorColor[2]}},
                      {"window", {data::kWindowColor[0], data::kWindowColor[1], data::kWindowColor[2]}}}},
                    {"max_upload_bytes", impl_->opt.max_upload_bytes},
                    {"max_samples", impl_->opt.max_samples}});
  });
}

Reply Service::rooms(const std::string& models_name) const {
  return guarded([&] {
    std::string type;
    if (!models_name.empty()) type = impl_->find_models(models_name, "models").set->room_type();
    json list = json::array();
    std::lock_guard<std::mutex> lock(impl_->mu);
    for (const auto& fp : impl_->rooms)
      if (type.empty() || fp.room.room_type == type) list.push_back(room_summary(fp));
    return ok_json({{"rooms", list}});
  });
}

Reply Service::room(const std::string& id) const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  for (const auto& fp : impl_->rooms)
    if (fp.id == id) {
      json j = room_summary(fp);
      j["room"] = room_doc(fp.room);
      return ok_json(j);
    }
  return error(404, "no floor plan with id \"" + id + "\" (GET /api/rooms lists them)");
}

Reply Service::upload(const std::string& name_in, const std::string& models_name, const std::string& bytes) {
  Impl& s = *impl_;
  if (bytes.size() > s.opt.max_upload_bytes)
    return error(413, "upload of " + std::to_string(bytes.size()) + " bytes is larger than the limit of " +
                          std::to_string(s.opt.max_upload_bytes) + " bytes (serve --max-upload-mb)");
  return guarded([&] {
    const ModelEntry& m = s.find_models(models_name, "models");
    if (bytes.empty()) throw InputError(SourceLoc{"upload", 0, 0, ""}, "empty upload");
    const std::string name = safe_id(name_in.empty() ? std::string("upload") : data::base_name(name_in));
    int k;
    {
      std::lock_guard<std::mutex> lock(s.mu);
      k = ++s.upload_count;
    }
    const fs::path dir = s.upload_root / ("u" + std::to_string(k));
    struct Cleanup {
      fs::path d;
      ~Cleanup() {
        std::error_code ec;
        fs::remove_all(d, ec);
      }
    } cleanup{dir};
    fs::create_directories(dir);
    const std::string shown = "upload:";
    fs::path target;
    const bool zip = bytes.size() >= 4 && bytes.compare(0, 4, "PK\x03\x04") == 0;
    try {
      if (zip) {
        data::ZipArchive za(std::vector<uint8_t>(bytes.begin(), bytes.end()), shown + name);
        uint64_t total = 0;
        int files = 0;
        std::vector<std::string> tops;
        for (const auto& mem : za.members()) {
          const std::string& n = mem.name;
          if (!n.empty() && n.back() == '/') continue;  // folder entry
          // Members stay inside the upload's folder: no absolute names, no "..", no backslashes.
          bool bad = n.empty() || n[0] == '/' || n.find('\\') != std::string::npos || n.find(':') != std::string::npos;
          for (const auto& part : fs::path(n)) bad = bad || part == ".." || part == ".";
          if (bad)
            throw InputError(SourceLoc{shown + name, 0, 0, n},
                             "zip member name leaves the upload's folder (absolute, \"..\" or a backslash)");
          if (++files > 512) throw InputError(SourceLoc{shown + name, 0, 0, ""}, "more than 512 files in the zip");
          total += mem.size;
          if (total > 4 * s.opt.max_upload_bytes)
            throw InputError(SourceLoc{shown + name, 0, 0, ""},
                             "the zip unpacks to more than 4x the upload limit of " +
                                 std::to_string(s.opt.max_upload_bytes) + " bytes");
          std::vector<uint8_t> content = za.extract(mem, 4 * s.opt.max_upload_bytes);
          if (n.size() > 5 && (n.compare(n.size() - 5, 5, ".json") == 0 || n.compare(n.size() - 6, 6, ".jsonl") == 0))
            check_json_depth(std::string(content.begin(), content.end()), shown + n);
          const fs::path out = dir / n;
          fs::create_directories(out.parent_path());
          data::write_file_atomic(out.string(), content);
          tops.push_back(fs::path(n).begin()->string());
        }
        if (files == 0) throw InputError(SourceLoc{shown + name, 0, 0, ""}, "the zip holds no files");
        // A zip of one room folder ("Bedroom-123/boxes.npz ...") is read as that folder.
        bool one_top = !data::path_exists((dir / "boxes.npz").string());
        for (const auto& t : tops) one_top = one_top && t == tops[0];
        target = one_top && fs::is_directory(dir / tops[0]) ? dir / tops[0] : dir;
      } else {
        check_json_depth(bytes, shown + name);
        std::string fname = name;
        if (fname.find('.') == std::string::npos) fname += ".json";
        target = dir / fname;
        data::write_file_atomic(target.string(), bytes);
      }
      infer::RoomInputOptions ri{m.set->room_type(), "", 0};
      std::vector<data::Room> rs = infer::read_room_input(target.string(), ri);
      if (rs.size() > 64) rs.resize(64);
      json list = json::array();
      std::vector<std::string> ids;
      {
        std::lock_guard<std::mutex> lock(s.mu);
        for (auto& r : rs) s.add_room(r, "upload " + name, "upload" + std::to_string(k) + "-", &ids);
        // Keep the last 256 uploaded rooms.
        int uploads = 0;
        for (const auto& fp : s.rooms) uploads += fp.source.rfind("upload ", 0) == 0;
        for (auto it = s.rooms.begin(); uploads > 256 && it != s.rooms.end();) {
          if (it->source.rfind("upload ", 0) == 0) {
            it = s.rooms.erase(it);
            --uploads;
          } else {
            ++it;
          }
        }
        for (const auto& id : ids)
          for (const auto& fp : s.rooms)
            if (fp.id == id) {
              json j = room_summary(fp);
              j["room"] = room_doc(fp.room);
              list.push_back(j);
            }
      }
      return ok_json({{"rooms", list}});
    } catch (const InputError& e) {
      // Messages name the upload, not the folder it was unpacked into.
      std::string msg = e.what();
      const std::string prefix = dir.string() + "/";
      for (size_t at; (at = msg.find(prefix)) != std::string::npos;) msg.replace(at, prefix.size(), shown);
      for (size_t at; (at = msg.find(dir.string())) != std::string::npos;) msg.replace(at, dir.string().size(), shown + name);
      throw InputError(msg);
    }
  });
}

Reply Service::sample(const std::string& body) {
  Impl& s = *impl_;
  const auto t0 = Clock::now();
  Prepared p;
  Reply bad = guarded([&] {
    p = s.prepare(body);
    return Reply{};
  });
  if (bad.status != 200) return bad;
  const double prepare_ms = ms_since(t0);

  // Queue: one pipeline at a time, queue_max waiting; more is "busy".
  {
    std::lock_guard<std::mutex> lock(s.mu);
    const int in_flight = s.waiting + (s.running ? 1 : 0);
    if (in_flight > s.opt.queue_max)
      return error(503, "busy: a sampling request is running and " + std::to_string(s.waiting) +
                            " are waiting (the queue holds " + std::to_string(s.opt.queue_max) +
                            "); try again when GET /api/progress shows \"busy\": false");
    ++s.waiting;
  }
  std::unique_lock<std::mutex> run_lock(s.run_mu);
  const auto t_run = Clock::now();
  {
    std::lock_guard<std::mutex> lock(s.mu);
    --s.waiting;
    s.running = true;
    s.run_task = infer::task_name(p.task);
    s.run_models = p.m->name;
    s.run_scenes = static_cast<int>(p.requests.size());
    s.run_line = "starting";
    s.run_start = t_run;
    auto it = s.ms_per_scene_step.find(p.m->name);
    s.run_estimate_ms = it == s.ms_per_scene_step.end()
                            ? 0.0
                            : it->second * static_cast<double>(p.requests.size()) * p.po.sampler.num_steps;
  }
  struct Done {
    Impl& s;
    Clock::time_point t;
    ~Done() {
      std::lock_guard<std::mutex> lock(s.mu);
      s.running = false;
      ++s.completed;
      s.last_ms = ms_since(t);
    }
  };
  LineBuf buf([&s](const std::string& line) {
    std::lock_guard<std::mutex> lock(s.mu);
    s.run_line = line;
  });
  std::ostream progress(&buf);
  p.po.progress = &progress;
  infer::PipelineResult res;
  Reply failed = guarded([&] {
    Done done{s, t_run};
    res = infer::run_pipeline(*p.m->set, p.requests, p.po);
    return Reply{};
  });
  if (failed.status == 200 && !p.requests.empty() && p.po.sampler.num_steps > 0) {
    std::lock_guard<std::mutex> lock(s.mu);
    s.ms_per_scene_step[p.m->name] =
        res.seconds * 1000.0 / (static_cast<double>(p.requests.size()) * p.po.sampler.num_steps);
  }
  run_lock.unlock();
  if (failed.status != 200) return failed;
  const double queue_ms = std::chrono::duration<double, std::milli>(t_run - t0).count() - prepare_ms;
  const auto t_post = Clock::now();

  return guarded([&] {
    json samples = json::array();
    for (const auto& r : res.rooms) samples.push_back({{"uid", r.uid}, {"room", room_doc(r)}});
    json out = {{"task", infer::task_name(p.task)},
                {"models", p.m->name},
                {"sampler", diffusion::describe(p.po.sampler) +
                                (p.po.box_sampler ? "; box stage " + diffusion::describe(*p.po.box_sampler) : "")},
                {"seed", p.seed},
                {"samples", samples},
                {"warnings", p.warnings}};
    if (p.task == Task::Graph) {
      relation::ComplianceReport total;
      json per = json::array();
      for (size_t k = 0; k < p.requests.size(); ++k) {
        relation::ComplianceReport one = relation::score_compliance(*p.requests[k].graph, res.rooms[k],
                                                                    *p.po.extractor);
        per.push_back({{"edges", graph_edges(*p.requests[k].graph, &one.got)}, {"overall", count_json(one.overall())}});
        total.add(one);
      }
      json rows = json::object();
      for (int r = 0; r < relation::kNumReportRows; ++r)
        rows[relation::report_row_name(static_cast<relation::ReportRow>(r))] =
            count_json(total.rows[static_cast<size_t>(r)]);
      out["compliance"] = {{"rows", rows}, {"overall", count_json(total.overall())}, {"samples", per}};
      out["graph"] = {{"nodes", graph_nodes(*p.requests[0].graph)}, {"edges", graph_edges(*p.requests[0].graph, nullptr)}};
    }
    json stages = json::array();
    for (const auto& t : res.timings)
      stages.push_back({{"stage", diffusion::stage_name(t.stage)}, {"ms", t.seconds * 1000.0}, {"scenes", t.scenes}});
    const double post_ms = ms_since(t_post);
    out["timing"] = {{"pipeline_ms", res.seconds * 1000.0},
                     {"prepare_ms", prepare_ms},
                     {"queue_ms", queue_ms},
                     {"post_ms", post_ms},
                     {"handler_ms", ms_since(t0)},
                     {"stages", stages}};
    if (res.refine.scenes > 0)
      out["refine"] = {{"ms", res.refine.seconds * 1000.0},
                       {"edges", res.refine.edges},
                       {"met_before", res.refine.satisfied_before},
                       {"met_after", res.refine.satisfied_after}};
    return ok_json(out);
  });
}

Reply Service::relations(const std::string& body) const {
  return guarded([&] {
    data::JsonCursor c = parse_request(body);
    if (!c.is_object()) c.fail("expected a JSON object {\"models\", \"room\"}");
    c.reject_unknown_keys({"models", "room"});
    const ModelEntry& m = impl_->find_models(c.get_string("models", ""), "/models");
    if (!c.has("room")) fail_field("/room", "required: a floor-plan id or a room JSON object");
    data::Room r = impl_->read_room(c.at("room"), m);
    relation::RelationGraph g = impl_->extractor(m).extract(r, relation::GraphKind::Sparse);
    return ok_json({{"graph", json::parse(relation::graph_to_json(g))},
                    {"nodes", graph_nodes(g)},
                    {"edges", graph_edges(g, nullptr)}});
  });
}

Reply Service::check_graph(const std::string& body) const {
  return guarded([&] {
    data::JsonCursor c = parse_request(body);
    if (!c.is_object()) c.fail("expected a JSON object {\"models\", \"graph\"}");
    c.reject_unknown_keys({"models", "graph"});
    const ModelEntry& m = impl_->find_models(c.get_string("models", ""), "/models");
    if (!c.has("graph")) fail_field("/graph", "required: a graph JSON object or its text (docs/prompts.md)");
    const data::JsonCursor g = c.at("graph");
    const std::string text = g.is_string() ? g.as_string() : g.raw().dump();
    relation::GraphJsonResult gr = relation::parse_graph_json(text, "request /graph", impl_->extractor(m).rules());
    return ok_json({{"graph", json::parse(relation::graph_to_json(gr.graph))},
                    {"nodes", graph_nodes(gr.graph)},
                    {"edges", graph_edges(gr.graph, nullptr)},
                    {"warnings", gr.warnings}});
  });
}

Reply Service::export_file(const std::string& body) const {
  return guarded([&] {
    data::JsonCursor c = parse_request(body);
    if (!c.is_object()) c.fail("expected a JSON object {\"models\", \"room\", \"format\"}");
    c.reject_unknown_keys({"models", "room", "format", "px", "floor"});
    const ModelEntry& m = impl_->find_models(c.get_string("models", ""), "/models");
    if (!c.has("room")) fail_field("/room", "required: a floor-plan id or a room JSON object");
    const data::Room r = impl_->read_room(c.at("room"), m);
    const std::string format = c.get_string("format", "json");
    const int px = get_int(c, "px", 512);
    const bool floor = get_bool(c, "floor", true);
    std::string stem = safe_id(r.uid);
    Reply rep;
    if (format == "json") {
      rep.body = room_doc(r).dump(2) + "\n";
      rep.content_type = "application/json";
      rep.filename = stem + ".json";
    } else if (format == "glb") {
      infer::MeshOptions mo;
      mo.floor = floor;
      const std::vector<uint8_t> glb = infer::mesh_to_glb(infer::room_box_mesh(r, m.set->vocab(), mo));
      rep.body.assign(glb.begin(), glb.end());
      rep.content_type = "model/gltf-binary";
      rep.filename = stem + ".glb";
    } else if (format == "png") {
      if (px < 16 || px > 4096) fail_field("/px", "expected 16..4096 pixels, got " + std::to_string(px));
      data::RenderOptions ro;
      ro.size = px;
      ro.floor = floor;
      const std::vector<uint8_t> png = data::encode_png(data::render_room(r, m.set->vocab(), ro));
      rep.body.assign(png.begin(), png.end());
      rep.content_type = "image/png";
      rep.filename = stem + ".png";
    } else {
      fail_field("/format", "expected \"json\", \"glb\" or \"png\", got \"" + format + "\"");
    }
    return rep;
  });
}

Reply Service::progress() const {
  const Impl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mu);
  json running = nullptr;
  if (s.running)
    running = {{"task", s.run_task},
               {"models", s.run_models},
               {"scenes", s.run_scenes},
               {"elapsed_ms", ms_since(s.run_start)},
               {"estimate_ms", s.run_estimate_ms > 0 ? json(s.run_estimate_ms) : json(nullptr)},
               {"line", s.run_line}};
  return ok_json({{"busy", s.running},
                  {"queued", s.waiting},
                  {"queue_max", s.opt.queue_max},
                  {"running", running},
                  {"completed", s.completed},
                  {"last_ms", s.last_ms}});
}

}  // namespace caslayout::serve
