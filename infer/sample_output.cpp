#include "infer/sample_output.h"

#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "data/room_json.h"
#include "infer/sample_output_files.h"

namespace caslayout::infer {

namespace {

void check_options(const OutputOptions& opt) {
  if (opt.out_dir.empty()) throw InputError(SourceLoc{"", 0, 0, "--out"}, "expected an output folder, got \"\"");
  if (opt.format != "room" && opt.format != "atiss")
    throw InputError(SourceLoc{"", 0, 0, "--format"}, "expected \"room\" or \"atiss\", got \"" + opt.format + "\"");
  if (opt.mesh != "" && opt.mesh != "obj" && opt.mesh != "glb")
    throw InputError(SourceLoc{"", 0, 0, "--mesh"}, "expected \"obj\", \"glb\" or \"\" (none), got \"" + opt.mesh + "\"");
  if (opt.render_px < 16 || opt.render_px > 4096)
    throw InputError(SourceLoc{"", 0, 0, "--render-px"},
                     detail::cat("expected 16..4096 pixels, got ", opt.render_px));
}

// File stem of a sample: its uid with every character outside [A-Za-z0-9._-]
// replaced by '_' ("room#3" -> "room_3"), so names are safe in shells, URLs
// and zip tools; collisions get "-<index>".
std::vector<std::string> sample_stems(const std::vector<data::Room>& samples) {
  std::vector<std::string> stems;
  std::set<std::string> used;
  for (size_t i = 0; i < samples.size(); ++i) {
    std::string s;
    for (char c : samples[i].uid) {
      bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
                c == '-';
      s += ok ? c : '_';
    }
    if (s.empty() || s[0] == '.') s = "sample_" + s;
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
  for (auto& [k, v] : data::room_to_json(r).items()) j[k] = v;
  return j.dump(2) + "\n";
}

}  // namespace

OutputReport write_samples(const std::vector<data::Room>& samples, const data::Vocab& vocab,
                           const OutputOptions& opt) {
  check_options(opt);
  StagedFiles staged;
  auto stems = sample_stems(samples);
  for (size_t i = 0; i < samples.size(); ++i) staged.add(stems[i] + ".json", single_room_json(samples[i]));
  OutputReport rep;
  rep.files = staged.commit(opt.out_dir);
  return rep;
}

}  // namespace caslayout::infer
