#pragma once
// Writes the rooms produced by `caslayout sample ...` to an output folder:
// per sample a canonical room JSON (or an ATISS room folder), a top-down PNG,
// a box mesh (.obj + .mtl or .glb), and one contact sheet per call. Every file
// is built in memory first and written atomically (temp + rename); if any
// write fails, the files this call already wrote are removed, so a failed call
// leaves nothing behind. File names and formats: docs/outputs.md.
#include <string>
#include <vector>

#include "data/layout.h"
#include "data/vocab.h"

namespace caslayout::infer {

struct OutputOptions {
  std::string out_dir;          // created if missing (one level)
  std::string format = "room";  // "room" (canonical JSON) | "atiss" (boxes.npz + room_mask.png folder)
  bool png = true;              // top-down render per sample
  bool contact_sheet = true;    // grid of the renders, uid under each
  std::string mesh = "obj";     // "", "obj", "glb"
  std::string model_table;      // "" = none; else a 3D-FUTURE model table used to set each object's jid
  int render_px = 256;          // side of the per-sample PNG
  bool floor = true;            // draw / export the floor polygon
};

struct OutputReport {
  std::vector<std::string> files;  // every path written, in write order
};

// Requires: every sample's labels are classes of `vocab`.
// Throws InputError for bad options (unknown format/mesh, render_px out of
// range, empty out_dir) and for an out_dir that cannot be created or written.
OutputReport write_samples(const std::vector<data::Room>& samples, const data::Vocab& vocab,
                           const OutputOptions& opt);

}  // namespace caslayout::infer
