#pragma once
// Writes the rooms produced by `caslayout sample ...` to an output folder:
// per sample a canonical room JSON (or an ATISS room folder), a top-down PNG,
// a box mesh (.obj + .mtl or .glb), and one contact sheet per call. Every file
// is built in memory first and written atomically (temp + rename); if any
// write fails, the files this call already wrote are removed, so a failed call
// leaves nothing behind. File names and formats: docs/outputs.md.
#include <string>
#include <vector>

#include "data/featcodes.h"
#include "data/layout.h"
#include "data/model_table.h"
#include "data/vocab.h"

namespace caslayout::infer {

struct OutputOptions {
  std::string out_dir;          // created if missing (one level)
  std::string format = "room";  // "room" (canonical JSON) | "atiss" (boxes.npz + room_mask.png folder)
  bool png = true;              // top-down render per sample
  bool contact_sheet = true;    // grid of the renders, uid under each
  std::string mesh = "obj";     // "", "obj", "glb"
  std::string model_table;      // "" = none; a feature-code table (.json, data/featcodes.h) or the
                                // Models.csv tables (folder or Models.csv) used to set each object's jid
  int render_px = 256;          // side of the per-sample PNG
  bool floor = true;            // draw / export the floor polygon
  // Extensions (defaults keep the behaviour above):
  const data::ModelTable* models = nullptr;         // preloaded size table; precedes model_table
  const data::FeatCodeTable* featcodes = nullptr;   // preloaded feature-code table; precedes both
  // [sample][object] -> the object's feature codes from stage 2 (empty = none);
  // only a feature-code table uses them.
  const std::vector<std::vector<std::vector<int>>>* feat_codes = nullptr;
  int sheet_max = 64;           // tiles per contact sheet; more samples give contact_sheet_000.png, _001, ...
  bool progress = false;        // one line on stderr: files and bytes written
};

struct OutputReport {
  std::vector<std::string> files;  // every path written, in write order
  int models_missing = 0;          // objects left without a jid by the model table (class has no model)
  int models_by_code = 0, models_by_size = 0;  // how the others were retrieved
};

// Files (docs/outputs.md), with <s> the sample uid made file-safe ("#" -> "_"):
//   format "room":  <s>.json, <s>.png, <s>.obj + <s>.mtl | <s>.glb
//   format "atiss": <s>/boxes.npz, <s>/room_mask.png, <s>/rendered_scene_<px>.png,
//                   <s>/<s>.obj + .mtl | .glb, and dataset_stats.txt +
//                   <room_type>_threed_front_splits.csv (every sample "test")
//   contact_sheet.png (or contact_sheet_000.png ... past sheet_max samples)
// With a model table, objects without a jid get the model with the nearest
// feature code within their class (a feature-code table and codes given), else
// the nearest size within the class; objects that already carry a jid keep it.
// Throws InputError for bad options (unknown format/mesh, render_px out of
// range, empty out_dir), for a sample that cannot be written (a label outside
// `vocab`, a NaN, no floor polygon with format "atiss") before anything is
// written, and for an out_dir that cannot be created or written (then nothing
// of this call is left behind).
// The option checks write_samples starts with, for callers that want bad
// flags refused before sampling: format, mesh, render_px, sheet_max, out_dir
// not empty, and a model_table path that names existing table files.
void check_output_options(const OutputOptions& opt);

OutputReport write_samples(const std::vector<data::Room>& samples, const data::Vocab& vocab,
                           const OutputOptions& opt);

}  // namespace caslayout::infer
