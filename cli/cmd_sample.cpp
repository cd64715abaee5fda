// caslayout sample generate|rearrange|complete|graph|edit: the cascaded sampler
// (infer/pipeline.h) on floor plans, rooms or relation graphs; outputs through
// infer/sample_output.h. Everything is read and sampled before anything is
// written, so a bad input leaves no files behind (exit 2).
#include <filesystem>
#include <iostream>

#include "cli/args.h"
#include "cli/command.h"
#include "cli/config_search.h"
#include "cli/json_out.h"
#include "cli/sample_input.h"
#include "cli/sample_reports.h"
#include "diffusion/sampler_spec.h"
#include "core/parallel.h"
#include "data/augment.h"
#include "infer/model_set.h"
#include "infer/pipeline.h"
#include "infer/sample_output.h"
#include "infer/tasks.h"
#include "relation/relation_config.h"

namespace caslayout::cli {
namespace {

namespace fs = std::filesystem;
using diffusion::StageId;
using infer::Task;

StageId parse_stage(const std::string& flag, const std::string& name) {
  for (StageId id : diffusion::all_stages())
    if (name == diffusion::stage_name(id)) return id;
  throw UsageError(flag + ": unknown stage \"" + name + "\" (expected type, property, relation_latent or box)");
}

struct Flags : RequestFlags {
  std::string models, out = "out/samples", sampler = "unipc", format = "room", mesh = "obj";
  std::string model_table, first_stage, last_stage, compliance_json, spacing, box_sampler;
  int steps = 0, seed = 0, batch = 16, threads = 1, render_px = 256;
  int refine_steps = 40;
  int refine_restarts = infer::RefineOptions{}.restarts;
  double guidance = 1.0, layout_guidance = 0.0;
  bool no_png = false, no_sheet = false, quiet = false, no_clip = false, no_ties = false, project_latents = false;
};
const char* task_help(Task t) {
  switch (t) {
    case Task::Generate:
      return "Generate layouts for floor plans (a canonical room JSON, an ATISS room folder or tree, a polygon JSON "
             "with optional doors and windows) or without one (--no-floor-plan): stages type -> property -> "
             "relation_latent -> box.";
    case Task::Rearrange:
      return "Rearrange the objects of rooms: their classes and sizes are kept exactly, positions and orientations "
             "are sampled (stages relation_latent -> box).";
    case Task::Complete:
      return "Complete partial rooms: the room's objects (or its first --keep-objects) are kept exactly; further "
             "objects are predicted and placed, with relation-latent gradient guidance towards the kept objects' "
             "relations.";
    case Task::Graph:
      return "Generate from a relation graph (the LLM/VLM JSON form, see docs/relations.md): the graph's objects "
             "are kept, their relation latents come from the VAE encoder of the graph, and missing objects are "
             "added unless --no-complete.";
    case Task::Edit:
      return "Edit rooms: the attributes chosen with --keep are kept exactly, everything else is regenerated "
             "(the object count is kept unless --add).";
  }
  return "";
}

// The flags only some tasks take.
void add_task_flags(ArgParser& p, Task task, Flags& f) {
  if (task == Task::Complete) {
    p.option("--keep-objects", &f.keep_objects, "K", "keep the first K objects of each room (-1 = all)");
    p.option("--guidance", &f.guidance, "W", "weight of the relation-latent gradient guidance (0 = off)");
  }
  if (task == Task::Graph) {
    p.option("--graph", &f.graph, "FILE", "relation graph JSON (object_list, element_list, relationships)");
    p.flag("--graph-from-room", &f.graph_from_room,
           "use each room's own sparse relation graph (extracted), e.g. to measure compliance on real rooms");
    p.flag("--no-complete", &f.no_complete, "do not add objects the graph does not list");
    p.flag("--room-sizes", &f.room_sizes,
           "with --graph-from-room: keep each object's size from its room (the property stage only adds feature "
           "codes), so the box stage is measured alone on the real objects and their graph");
    p.option("--compliance-json", &f.compliance_json, "FILE", "write the per-category compliance as JSON");
    p.option("--refine-steps", &f.refine_steps, "N",
             "relation refinement after sampling: at most N sweeps moving the graph's objects towards its edges "
             "(0 = the model's layout as sampled; see docs/inference.md)");
    p.option("--refine-restarts", &f.refine_restarts, "R",
             "refinement runs per scene, each visiting the objects in another order; the one meeting the most "
             "edges is kept (fewer = faster, lower compliance)");
    p.flag("--no-symmetry-ties", &f.no_ties,
           "do not give the two objects of a symmetry edge one size and one set of feature codes after the "
           "property stage");
  }
  if (task == Task::Edit) {
    p.option("--keep", &f.keeps, "SEL=ATTRS",
             "keep attributes (type, size, position, rotation, box, all) of objects SEL (index, class or all); "
             "repeatable");
    p.flag("--add", &f.add, "let the type stage add objects in free slots");
  }
}

void add_flags(ArgParser& p, Task task, Flags& f) {
  p.option("--models", &f.models, "DIR", "model set: the output folder of `caslayout train` (type/, property/, ...)");
  p.option("--room", &f.room, "PATH",
           "floor plan(s): polygon JSON, canonical room JSON, ATISS room folder or ATISS tree");
  p.option("--split", &f.split, "SPLIT", "with an ATISS tree: rooms of this split only (train, val, test)");
  p.option("--limit", &f.limit, "N", "at most N rooms (0 = all)");
  if (task == Task::Generate || task == Task::Graph || task == Task::Rearrange)
    p.flag("--no-floor-plan", &f.no_floor_plan, "sample without a floor plan (no walls, doors or windows)");
  p.option("--n", &f.n, "N", "samples per room");
  p.option("--out", &f.out, "DIR", "output folder");
  p.option("--sampler", &f.sampler, "NAME", "sampler preset: ddpm, ddim, dpm++2m (dpmpp2m), dpm++3m (dpmpp3m), unipc");
  p.option("--steps", &f.steps, "N", "sampler steps (0 = the preset's: ddpm 1000, ddim 50, dpm++ 25, unipc 15)");
  p.option("--spacing", &f.spacing, "NAME",
           "where the steps fall (docs/design/samplers.md): leading, trailing, linspace, lu, karras or logsnr "
           "(lu, karras, logsnr: dpm++ and unipc only; default: the preset's)");
  p.option("--box-sampler", &f.box_sampler, "PRESET[:STEPS]",
           "the box stage's own sampler preset with its default spacing, e.g. ddpm:15 (default: --sampler, --steps "
           "and --spacing as the other stages)");
  p.option("--seed", &f.seed, "S", "random seed (sample k of a run always gets the same noise)");
  p.option("--batch", &f.batch, "B", "scenes per network batch");
  p.option("--threads", &f.threads, "T", "worker threads (0 = all cores)");
  p.option("--first-stage", &f.first_stage, "STAGE", "run the cascade from this stage (type, property, relation_latent, box)");
  p.option("--last-stage", &f.last_stage, "STAGE", "... up to this stage");
  p.option("--format", &f.format, "FMT", "room (canonical JSON per sample) or atiss (ATISS room folders)");
  p.option("--mesh", &f.mesh, "KIND", "box mesh per sample: obj, glb or none");
  p.flag("--no-png", &f.no_png, "no top-down PNG per sample");
  p.flag("--no-contact-sheet", &f.no_sheet, "no contact sheet");
  p.option("--render-px", &f.render_px, "PX", "side of the per-sample PNG");
  p.option("--model-table", &f.model_table, "FILE", "3D-FUTURE model table: set each object's model id");
  p.option("--relations", &f.relations, "FILE", "relation config (default: configs/relations/<room type>.json)");
  p.flag("--no-clip", &f.no_clip, "do not clip x0 estimates to the data range (see docs/inference.md)");
  p.flag("--project-latents", &f.project_latents,
         "after the relation_latent stage, decode its latents into a graph with the relation VAE and encode that "
         "graph again (scenes without an input graph; docs/inference.md)");
  p.option("--layout-guidance", &f.layout_guidance, "W",
           "guide the box stage's estimates out of walls and other objects with weight W (0 = off, the networks "
           "alone; docs/inference.md)");
  p.flag("--quiet", &f.quiet, "no progress lines");
  add_task_flags(p, task, f);
  p.epilog("Examples:\n  caslayout sample " + std::string(infer::task_name(task)) +
           " --models runs/bedroom_cpu --room samples/ssr3dfront/bedroom --split test --limit 4 --n 2 --out out/\n"
           "Outputs: <uid>.json, <uid>.png, <uid>.obj per sample (uid \"<room uid>#<k>\", '#' written as '_'), "
           "contact_sheet.png. See docs/inference.md.");
}

void check_flags(Task task, Flags& f) {
  if (f.models.empty()) throw UsageError("--models DIR is required (the output folder of `caslayout train`)");
  if (f.n <= 0) throw UsageError("--n expects a positive number of samples");
  if (f.batch <= 0) throw UsageError("--batch expects a positive number");
  if (f.steps < 0) throw UsageError("--steps expects a positive number (or 0 for the preset's)");
  if (f.threads < 0) throw UsageError("--threads expects 0 (all cores) or a positive number");
  if (f.room.empty() && !f.no_floor_plan)
    throw UsageError("--room PATH is required" + std::string(task == Task::Generate || task == Task::Graph
                                                                 ? " (or --no-floor-plan)"
                                                                 : ""));
  if (task == Task::Graph && f.graph.empty() == !f.graph_from_room)
    throw UsageError("give exactly one of --graph FILE and --graph-from-room");
  if (task == Task::Graph && f.graph_from_room && f.room.empty())
    throw UsageError("--graph-from-room needs --room");
  if (task == Task::Graph && f.room_sizes && !f.graph_from_room)
    throw UsageError("--room-sizes needs --graph-from-room (the sizes come from the rooms the graphs were taken from)");
  if (task == Task::Edit && f.keeps.empty()) throw UsageError("edit needs at least one --keep SEL=ATTRS");
  if (f.refine_steps < 0 || f.refine_steps > 10000)
    throw UsageError("--refine-steps expects a number of sweeps from 0 (off) to 10000, found " +
                     std::to_string(f.refine_steps));
  if (f.refine_restarts < 1 || f.refine_restarts > 100)
    throw UsageError("--refine-restarts expects a number of runs from 1 to 100, found " +
                     std::to_string(f.refine_restarts));
  if (f.mesh == "none") f.mesh = "";
}

// --box-sampler PRESET[:STEPS]: a preset with its own spacing, optionally its step count.
diffusion::SamplerConfig box_sampler_config(const std::string& text) {
  try {
    return diffusion::parse_sampler_spec(text, "--box-sampler");
  } catch (const InputError& e) {
    throw UsageError(e.what());
  }
}

infer::PipelineOptions pipeline_options(Task task, const Flags& f) {
  diffusion::SamplerConfig sc;
  try {
    sc = diffusion::sampler_preset(f.sampler);
  } catch (const InputError& e) {
    throw UsageError(std::string("--sampler: ") + e.what());
  }
  if (f.steps > 0) sc.num_steps = f.steps;
  if (!f.spacing.empty()) {
    try {
      sc.spacing = diffusion::parse_spacing(f.spacing);
    } catch (const InputError& e) {
      throw UsageError(std::string("--spacing: ") + e.what());
    }
  }
  infer::PipelineOptions po;
  po.sampler = sc;
  if (!f.box_sampler.empty()) po.box_sampler = box_sampler_config(f.box_sampler);
  po.seed = static_cast<uint64_t>(static_cast<uint32_t>(f.seed));
  po.batch = f.batch;
  po.clip_x0 = !f.no_clip;
  po.project_latents = f.project_latents;
  po.first = f.first_stage.empty() ? infer::task_first_stage(task) : parse_stage("--first-stage", f.first_stage);
  po.last = f.last_stage.empty() ? StageId::Box : parse_stage("--last-stage", f.last_stage);
  if (!po.stage_order_ok()) throw UsageError("--first-stage comes after --last-stage");
  po.guidance_weight = task == Task::Complete ? f.guidance : 0.0;
  po.refine.steps = task == Task::Graph ? f.refine_steps : 0;
  po.refine.restarts = f.refine_restarts;
  po.symmetry_ties = task == Task::Graph && !f.no_ties;
  if (po.guidance_weight < 0) throw UsageError("--guidance expects a weight >= 0");
  po.layout_guidance = f.layout_guidance;
  if (!(f.layout_guidance >= 0)) throw UsageError("--layout-guidance expects a weight >= 0");
  return po;
}

infer::OutputOptions output_options(const Flags& f) {
  infer::OutputOptions oo;
  oo.out_dir = f.out;
  oo.format = f.format;
  oo.png = !f.no_png;
  oo.contact_sheet = !f.no_sheet;
  oo.mesh = f.mesh;
  oo.model_table = f.model_table;
  oo.render_px = f.render_px;
  oo.floor = !f.no_floor_plan;
  oo.progress = !f.quiet;
  infer::check_output_options(oo);  // bad output flags fail before any sampling
  return oo;
}

// The models of the stages the run needs (and the VAE where the task reads it).
std::unique_ptr<infer::ModelSet> load_models(Task task, const Flags& f, const infer::PipelineOptions& po) {
  infer::LoadModelsOptions lo;
  for (StageId id : diffusion::all_stages())
    if (po.runs(id)) lo.required.push_back(id);
  lo.require_vae = task == Task::Graph || (task == Task::Complete && po.guidance_weight > 0);
  std::unique_ptr<infer::ModelSet> models = infer::ModelSet::load(f.models, lo);
  if (!f.quiet)
    for (const auto& line : models->describe()) std::cerr << "models: " << line << "\n";
  return models;
}

// Flags -> models and rooms -> pipeline -> reports and files. Everything is read and
// sampled before anything is written.
int run_task(Task task, const std::vector<std::string>& args) {
  ArgParser p(std::string("sample ") + infer::task_name(task), task_help(task));
  Flags f;
  add_flags(p, task, f);
  if (!p.parse(args)) return 0;
  check_flags(task, f);
  set_num_threads(f.threads);
  infer::PipelineOptions po = pipeline_options(task, f);
  const infer::OutputOptions oo = output_options(f);
  std::unique_ptr<infer::ModelSet> models = load_models(task, f, po);
  infer::TaskInput ti = task_input(task, f, *models, [](int skipped) {
    std::cerr << "sample: " << skipped << " rooms skipped (more objects than the models' slots)\n";
  });

  std::unique_ptr<relation::RelationExtractor> extractor;
  if (task == Task::Complete || task == Task::Graph) {
    extractor = std::make_unique<relation::RelationExtractor>(
        relation::resolve_relation_config(models->room_type(), f.relations, config_search_dirs()));
    po.extractor = extractor.get();
  }
  if (task == Task::Graph) read_graphs(f, *models, *extractor, &ti);
  std::vector<infer::SceneRequest> requests = infer::make_requests(ti);
  if (!f.quiet)
    std::cerr << "sample " << infer::task_name(task) << ": " << requests.size() << " scenes (" << ti.rooms.size()
              << " rooms x " << f.n << "), " << diffusion::describe(po.sampler)
              << (po.box_sampler ? ", box stage " + diffusion::describe(*po.box_sampler) : std::string())
              << ", batch " << f.batch << ", seed "
              << f.seed << "\n";
  if (!f.quiet) po.progress = &std::cerr;

  infer::PipelineResult res = infer::run_pipeline(*models, requests, po);
  nlohmann::json compliance_json;
  if (task == Task::Graph) compliance_json = report_compliance(requests, res, *extractor);
  infer::OutputReport rep = infer::write_samples(res.rooms, models->vocab(), oo);
  if (!f.compliance_json.empty()) write_json_atomic(f.compliance_json, compliance_json);
  report_timings(RunSummary{task, requests.size(), rep.files.size(), f.out}, po, res);
  return 0;
}

int run_generate(const std::vector<std::string>& a) { return run_task(Task::Generate, a); }
int run_rearrange(const std::vector<std::string>& a) { return run_task(Task::Rearrange, a); }
int run_complete(const std::vector<std::string>& a) { return run_task(Task::Complete, a); }
int run_graph(const std::vector<std::string>& a) { return run_task(Task::Graph, a); }
int run_edit(const std::vector<std::string>& a) { return run_task(Task::Edit, a); }

}  // namespace

CL_COMMAND("sample generate", "sample layouts for floor plans (or none) with the cascaded models", run_generate);
CL_COMMAND("sample rearrange", "new arrangements of given objects (classes and sizes kept)", run_rearrange);
CL_COMMAND("sample complete", "complete partial layouts (given objects kept, more added)", run_complete);
CL_COMMAND("sample graph", "layouts from a relation graph (LLM/VLM JSON form)", run_graph);
CL_COMMAND("sample edit", "regenerate chosen attributes of a layout, keep the rest", run_edit);

}  // namespace caslayout::cli
