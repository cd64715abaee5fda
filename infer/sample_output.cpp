#include "infer/sample_output.h"

#include <cmath>
#include <iostream>
#include <memory>
#include <set>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "data/atiss_write.h"
#include "data/file_util.h"
#include "data/image_io.h"
#include "data/render.h"
#include "data/room_json.h"
#include "infer/contact_sheet.h"
#include "infer/mesh_export.h"
#include "infer/sample_output_files.h"
#include "infer/sample_output_models.h"

namespace caslayout::infer {

namespace {

void check_flags(const OutputOptions& opt) {
  if (opt.out_dir.empty()) throw InputError(SourceLoc{"", 0, 0, "--out"}, "expected an output folder, got \"\"");
  if (opt.format != "room" && opt.format != "atiss")
    throw InputError(SourceLoc{"", 0, 0, "--format"}, "expected \"room\" or \"atiss\", got \"" + opt.format + "\"");
  if (opt.mesh != "" && opt.mesh != "obj" && opt.mesh != "glb")
    throw InputError(SourceLoc{"", 0, 0, "--mesh"},
                     "expected \"obj\", \"glb\" or \"\" (none), got \"" + opt.mesh + "\"");
  if (opt.render_px < 16 || opt.render_px > 4096)
    throw InputError(SourceLoc{"", 0, 0, "--render-px"}, detail::cat("expected 16..4096 pixels, got ", opt.render_px));
  if (opt.sheet_max < 1)
    throw InputError(SourceLoc{"", 0, 0, "sheet_max"}, detail::cat("expected at least 1, got ", opt.sheet_max));
}

// A sample that would write garbage is refused before anything is staged.
void check_sample(const data::Room& r, size_t index, const data::Vocab& vocab) {
  auto fail = [&](const std::string& field, const std::string& what) {
    throw InputError(SourceLoc{"", 0, 0, field}, detail::cat("sample ", index, " (\"", r.uid, "\"): ", what));
  };
  if (r.room_type != vocab.room_type)
    fail("/room_type", "room type \"" + r.room_type + "\" but the vocabulary is for " + vocab.room_type);
  auto finite_obb = [&](const data::Obb& b, const std::string& field) {
    for (double v : {b.cx, b.cy, b.cz, b.hx, b.hy, b.hz, b.theta})
      if (!std::isfinite(v)) fail(field, "non-finite number (NaN or inf)");
  };
  for (size_t i = 0; i < r.objects.size(); ++i) {
    const std::string field = "/objects/" + std::to_string(i);
    if (vocab.class_index(r.objects[i].label) < 0)
      fail(field + "/label", "class \"" + r.objects[i].label + "\" is not in the " + vocab.room_type +
                                 " vocabulary (" + vocab.source + ")");
    finite_obb(r.objects[i].obb, field);
  }
  for (size_t i = 0; i < r.elements.size(); ++i) finite_obb(r.elements[i].obb, "/elements/" + std::to_string(i));
  for (size_t i = 0; i < r.floor_polygon.size(); ++i)
    if (!std::isfinite(r.floor_polygon[i][0]) || !std::isfinite(r.floor_polygon[i][1]))
      fail("/floor_polygon_xz/" + std::to_string(i), "non-finite number (NaN or inf)");
  if (!std::isfinite(r.ceiling)) fail("/ceiling", "non-finite number (NaN or inf)");
}

// File stem of a sample: its uid with every character outside [A-Za-z0-9._-]
// replaced by '_' ("room#3" -> "room_3"), so names are safe in shells, URLs
// and zip tools; collisions get "-<k>".
std::vector<std::string> sample_stems(const std::vector<data::Room>& samples) {
  std::vector<std::string> stems;
  std::set<std::string> used;
  for (const auto& r : samples) {
    std::string s;
    for (char c : r.uid) {
      bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
                c == '-';
      s += ok ? c : '_';
    }
    if (s.empty() || s[0] == '.') s = "sample_" + s;
    // Names the call writes itself must stay distinct from sample folders and files.
    if (s.rfind("contact_sheet", 0) == 0 || s == "dataset_stats.txt") s = "sample_" + s;
    std::string base = s;
    for (int k = 1; used.count(s); ++k) s = base + "-" + std::to_string(k);
    used.insert(s);
    stems.push_back(s);
  }
  return stems;
}

std::string single_room_json(const data::Room& r) {
  nlohmann::json j = nlohmann::json::object();
  j["format"] = "caslayout-room";
  j["version"] = data::kRoomJsonVersion;
  const nlohmann::json body = data::room_to_json(r);  // named: items() of a temporary would dangle
  for (const auto& [k, v] : body.items()) j[k] = v;
  return j.dump(2) + "\n";
}

void stage_mesh(const data::Room& r, const data::Vocab& vocab, const OutputOptions& opt, const std::string& prefix,
                const std::string& stem, StagedFiles* staged) {
  if (opt.mesh.empty()) return;
  MeshOptions mo;
  mo.floor = opt.floor;
  SceneMesh m = room_box_mesh(r, vocab, mo);
  if (opt.mesh == "obj") {
    staged->add(prefix + stem + ".obj", mesh_to_obj(m, stem + ".mtl"));
    staged->add(prefix + stem + ".mtl", mesh_to_mtl(m));
  } else {
    staged->add(prefix + stem + ".glb", mesh_to_glb(m));
  }
}

}  // namespace

void check_output_options(const OutputOptions& opt) {
  check_flags(opt);
  if (!opt.model_table.empty()) {
    const std::string& p = opt.model_table;
    if (p.size() > 5 && p.compare(p.size() - 5, 5, ".json") == 0) {
      if (!data::path_exists(p) || data::is_directory(p))
        throw InputError(SourceLoc{p, 0, 0, "--model-table"}, "no such feature-code table file");
    } else {
      data::model_table_files(p);  // throws naming the missing CSV
    }
  }
}

namespace {

// Each sample's 3D-FUTURE model id (--model-table, or the tables the caller gave).
void assign_models(const data::Vocab& vocab, const OutputOptions& opt, std::vector<data::Room>* samples,
                   OutputReport* rep) {
  ModelLibrary lib;
  if (opt.featcodes) lib.featcodes = opt.featcodes;
  else if (opt.models) lib.sizes = opt.models;
  else load_model_library(opt.model_table, vocab, &lib);
  const std::string rt = lib.featcodes ? lib.featcodes->room_type : lib.sizes->room_type;
  if (rt != vocab.room_type)
    throw InputError(SourceLoc{"", 0, 0, "--model-table"},
                     "the model table is for " + rt + ", the samples are " + vocab.room_type);
  if (opt.feat_codes && opt.feat_codes->size() != samples->size())
    throw InputError(SourceLoc{"", 0, 0, "feat_codes"},
                     detail::cat("feature codes for ", opt.feat_codes->size(), " samples, expected ", samples->size()));
  RetrievalCounts n = assign_model_ids(samples, lib, opt.feat_codes);
  rep->models_missing = n.missing;
  rep->models_by_code = n.by_code;
  rep->models_by_size = n.by_size;
}

// One sample's files: its room (canonical JSON or an ATISS folder), PNG and mesh;
// its render joins `renders` for the contact sheet.
void stage_sample(const data::Room& r, const std::string& s, const data::Vocab& vocab, const OutputOptions& opt,
                  data::AtissWriteOptions& ao, StagedFiles* staged, std::vector<data::Image>* renders) {
  const bool atiss = opt.format == "atiss";
  const std::string prefix = atiss ? s + "/" : "";
  if (atiss) {
    ao.scene_id = s;  // file-safe, so the split CSV stays one field per column
    data::AtissRoomFiles f = data::atiss_room_files(r, ao);
    staged->add(prefix + "boxes.npz", std::move(f.boxes_npz));
    staged->add(prefix + "room_mask.png", std::move(f.room_mask_png));
  } else {
    staged->add(s + ".json", single_room_json(r));
  }
  if (opt.png || opt.contact_sheet) {
    data::RenderOptions ro;
    ro.size = opt.render_px;
    ro.floor = opt.floor;
    data::Image img = data::render_room(r, vocab, ro);
    if (opt.png)
      staged->add(atiss ? prefix + "rendered_scene_" + std::to_string(opt.render_px) + ".png" : s + ".png",
                  data::encode_png(img));
    if (opt.contact_sheet) renders->push_back(std::move(img));
  }
  stage_mesh(r, vocab, opt, prefix, s, staged);
}

// contact_sheet.png (or contact_sheet_NNN.png, sheet_max renders each), captioned with the uids.
void stage_contact_sheets(const std::vector<data::Image>& renders, const std::vector<data::Room>& samples,
                          const OutputOptions& opt, StagedFiles* staged) {
  const size_t per = static_cast<size_t>(opt.sheet_max);
  const size_t sheets = (renders.size() + per - 1) / per;
  for (size_t k = 0; k < sheets; ++k) {
    std::vector<data::Image> tiles(renders.begin() + k * per, renders.begin() + std::min(renders.size(), (k + 1) * per));
    std::vector<std::string> caps;
    for (size_t i = k * per; i < k * per + tiles.size(); ++i) caps.push_back(samples[i].uid);
    char name[40];
    std::snprintf(name, sizeof name, "contact_sheet_%03zu.png", k);
    staged->add(sheets == 1 ? std::string("contact_sheet.png") : std::string(name),
                data::encode_png(contact_sheet(tiles, caps)));
  }
}

}  // namespace

OutputReport write_samples(const std::vector<data::Room>& samples_in, const data::Vocab& vocab,
                           const OutputOptions& opt) {
  check_output_options(opt);
  for (size_t i = 0; i < samples_in.size(); ++i) check_sample(samples_in[i], i, vocab);
  OutputReport rep;
  std::vector<data::Room> samples = samples_in;
  if (opt.featcodes || opt.models || !opt.model_table.empty()) assign_models(vocab, opt, &samples, &rep);

  const auto stems = sample_stems(samples);
  StagedFiles staged;
  std::vector<data::Image> renders;
  data::AtissWriteOptions ao;
  ao.vocab = &vocab;
  for (size_t i = 0; i < samples.size(); ++i) stage_sample(samples[i], stems[i], vocab, opt, ao, &staged, &renders);
  if (opt.format == "atiss" && !samples.empty()) {
    staged.add("dataset_stats.txt", data::atiss_dataset_stats(samples, ao));
    // A split CSV names the tree's room type for `data import` (and ATISS's loaders).
    std::string csv;
    for (const auto& s : stems) csv += s + ",test\n";
    staged.add(vocab.room_type + "_threed_front_splits.csv", csv);
  }
  if (opt.contact_sheet && !renders.empty()) stage_contact_sheets(renders, samples, opt, &staged);
  if (opt.progress)
    std::cerr << "writing " << staged.size() << " files (" << staged.total_bytes() / 1024 << " KiB) to "
              << opt.out_dir << "\n";
  rep.files = staged.commit(opt.out_dir);
  return rep;
}

}  // namespace caslayout::infer
