#include "data/room_loader.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <set>

#include "core/error.h"
#include "data/atiss_filter.h"
#include "data/csv_table.h"
#include "data/file_util.h"
#include "data/front_io.h"
#include "data/npz_io.h"
#include "data/room_json.h"
#include "data/validate.h"
#include "data/vocab.h"

namespace caslayout::data {

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

bool is_canonical_name(const std::string& name) { return ends_with(name, ".json") || ends_with(name, ".jsonl"); }

std::string sniff_json_file(const std::string& path) {
  std::string text = read_text_file(path);
  std::string head = text.substr(0, 4096);
  if (head.find("\"format\"") != std::string::npos) return "caslayout-json";
  if (text.find("\"furniture\"") != std::string::npos && text.find("\"scene\"") != std::string::npos)
    return "3dfront";
  return "caslayout-json";
}

bool split_selected(const std::string& want, const std::string& split) {
  if (want.empty()) return true;
  if (want == "train+val") return split == "train" || split == "val";
  return want == split;
}

void check_split_option(const std::string& s) {
  if (!s.empty() && s != "train" && s != "val" && s != "test" && s != "train+val")
    throw InputError(SourceLoc{"", 0, 0, "--split"}, "expected train, val, test or train+val, found \"" + s + "\"");
}

void progress_line(bool on, const char* what, size_t done, size_t total) {
  if (!on) return;
  if (done == total || done % 100 == 0) {
    std::cerr << "\r  " << what << " " << done << "/" << total << std::flush;
    if (done == total) std::cerr << "\n";
  }
}

struct ManifestRow {
  int n_source = -1, n_dropped = -1;
  double ceiling = 0;
  bool has_reasons = false;
  bool scale_flag = false;
};

std::map<std::string, ManifestRow> read_manifest(const std::string& path) {
  std::map<std::string, ManifestRow> out;
  CsvTable t = read_csv(path, true);
  size_t c_uid = t.column("scene_uid");
  bool has_src = t.has_column("n_objects_source"), has_drop = t.has_column("n_dropped");
  bool has_ceil = t.has_column("ceiling_height"), has_why = t.has_column("strict_filter_fail_reasons");
  for (size_t i = 0; i < t.rows.size(); ++i) {
    ManifestRow m;
    if (has_src) m.n_source = static_cast<int>(t.number(i, t.column("n_objects_source")));
    if (has_drop) m.n_dropped = static_cast<int>(t.number(i, t.column("n_dropped")));
    if (has_ceil && !t.rows[i][t.column("ceiling_height")].empty()) m.ceiling = t.number(i, t.column("ceiling_height"));
    if (has_why) {
      // The instance scales of the source objects are not stored in boxes.npz;
      // the manifest records only whether one was outside ATISS's range.
      m.has_reasons = true;
      m.scale_flag = t.rows[i][t.column("strict_filter_fail_reasons")].find("instance_scale_outside") !=
                     std::string::npos;
    }
    out[t.rows[i][c_uid]] = m;
  }
  return out;
}

struct Collector {
  const LoadOptions& opt;
  LoadReport& rep;
  std::vector<Room> rooms;
  std::set<std::string> uids;

  // Validates, filters and selects one candidate room; bad rooms are skipped
  // (or fatal with strict).
  void offer(Room r, RoomFacts facts, const std::string& source, const DataConfig& cfg, bool enforce_limits) {
    ValidateOptions vo;
    vo.vocab = &cfg.vocab;
    if (enforce_limits) {
      vo.max_furniture = cfg.max_furniture;
      vo.max_elements = cfg.max_elements;
      vo.limits_source = cfg.source;
    }
    std::vector<std::string> errs;
    for (const auto& is : validate_room(r, vo)) {
      if (is.warning) rep.warnings.push_back(r.uid + ": " + is.field + ": " + is.message);
      else errs.push_back(is.field + ": " + is.message);
    }
    if (!uids.insert(r.uid).second) errs.push_back("/uid: duplicate room uid \"" + r.uid + "\"");
    if (!errs.empty()) {
      std::string why = errs[0];
      if (errs.size() > 1) why += detail::cat(" (and ", errs.size() - 1, " more)");
      skip(source, why);
      return;
    }
    if (opt.filter == "atiss") {
      auto why = atiss_filter_reasons(r, facts, cfg);
      if (!why.empty()) {
        std::string s;
        for (const auto& w : why) s += (s.empty() ? "" : ";") + w;
        rep.filtered.push_back({r.uid, "atiss filter: " + s});
        return;
      }
    }
    if (!split_selected(opt.split, r.split)) {
      rep.filtered.push_back({r.uid, "split \"" + r.split + "\" not selected"});
      return;
    }
    rooms.push_back(std::move(r));
    rep.facts.push_back(std::move(facts));
  }
  void skip(const std::string& source, const std::string& why) {
    if (opt.strict) throw InputError(SourceLoc{source, 0, 0, ""}, why + " (--strict: stopping at the first bad room)");
    rep.skipped.push_back({source, why});
  }
};

const DataConfig& config_for(const LoadOptions& opt, const std::string& room_type) {
  if (opt.config) {
    if (opt.config->room_type != room_type)
      throw InputError(SourceLoc{opt.config->source, 0, 0, "room_type"},
                       "the data config is for " + opt.config->room_type + ", the rooms are " + room_type);
    return *opt.config;
  }
  return builtin_data_config(room_type);
}

void load_atiss_tree(const std::string& dir, const LoadOptions& opt, Collector& col) {
  LoadReport& rep = col.rep;
  AtissTreeFiles tree = scan_atiss_tree(dir);
  std::string rt = opt.room_type;
  if (rt.empty()) {
    std::string hint = !tree.room_type_hint.empty() ? tree.room_type_hint : base_name(dir);
    try {
      rt = canonical_room_type(hint);
    } catch (const InputError&) {
      throw InputError(SourceLoc{dir, 0, 0, ""},
                       "cannot tell the room type of this ATISS tree from \"" + hint +
                           "\"; name it with --room-type bedroom|livingroom|diningroom");
    }
  }
  rt = canonical_room_type(rt);
  rep.room_type = rt;
  const DataConfig& cfg = config_for(opt, rt);
  AtissRoomOptions ao;
  ao.room_type = rt;
  ao.vocab = &cfg.vocab;
  ao.wall_merge_turn_deg = cfg.wall_merge_turn_deg;
  ao.verify_mask = opt.verify_masks;
  ao.mask_extent = cfg.mask_extent;
  ao.mask_size = cfg.render_size;
  if (!tree.stats.empty()) ao.class_labels = read_stats_class_labels(tree.stats);
  std::map<std::string, std::string> splits;
  if (!tree.split_csv.empty()) splits = read_split_csv(tree.split_csv);
  else rep.warnings.push_back(dir + ": no <type>_threed_front_splits.csv; rooms have no split");
  std::map<std::string, ManifestRow> manifest;
  if (!tree.manifest.empty()) manifest = read_manifest(tree.manifest);
  rep.candidates += tree.room_dirs.size();
  size_t done = 0, not_in_csv = 0;
  for (const auto& rd : tree.room_dirs) {
    progress_line(opt.progress, "read", ++done, tree.room_dirs.size());
    AtissRoomResult res;
    std::string uid = base_name(rd);
    auto mit = manifest.find(uid);
    ao.ceiling = (mit != manifest.end() && mit->second.ceiling > 0) ? mit->second.ceiling : cfg.default_ceiling;
    try {
      res = read_atiss_room(rd, ao);
    } catch (const InputError& e) {
      col.skip(rd, e.what());
      continue;
    }
    for (auto& w : res.warnings) rep.warnings.push_back(std::move(w));
    if (!splits.empty()) {
      auto it = splits.find(res.facts.room_id);
      if (it != splits.end()) res.room.split = it->second;
      else ++not_in_csv;
    }
    if (mit != manifest.end()) {
      res.facts.n_source_objects = mit->second.n_source;
      res.facts.n_unmapped = mit->second.n_dropped;
      res.facts.scale_flag_known = mit->second.has_reasons;
      res.facts.scale_out_of_range = mit->second.scale_flag;
    } else {
      // Without a manifest the tree shows only the mapped objects.
      res.facts.n_source_objects = static_cast<int>(res.room.objects.size());
      res.facts.n_unmapped = 0;
    }
    if (res.mask_agreement >= 0) rep.mask_agreement.push_back({res.room.uid, res.mask_agreement});
    col.offer(std::move(res.room), std::move(res.facts), rd, cfg, false);
  }
  if (not_in_csv > 0)
    rep.warnings.push_back(detail::cat(not_in_csv, " rooms of ", dir, " are not in the split CSV (split left empty)"));
}

void load_atiss_room_dir(const std::string& dir, const LoadOptions& opt, Collector& col) {
  std::string rt = opt.room_type;
  if (rt.empty()) {
    // A lone folder: the scene type tells bedrooms from living/dining rooms.
    NpzFile z = read_npz(join_path(dir, "boxes.npz"));
    std::string st = z.has("scene_type") && z.get("scene_type").dtype == DType::Str &&
                             z.get("scene_type").numel() == 1
                         ? z.get("scene_type").to_strings()[0]
                         : "";
    if (st.find("bed") != std::string::npos) rt = "bedroom";
    else if (st.find("living") != std::string::npos) rt = "livingroom";
    else if (st.find("dining") != std::string::npos) rt = "diningroom";
    else
      throw InputError(SourceLoc{dir, 0, 0, "scene_type"},
                       "cannot tell the room type (scene_type \"" + st + "\"); pass --room-type");
  }
  rt = canonical_room_type(rt);
  col.rep.room_type = rt;
  const DataConfig& cfg = config_for(opt, rt);
  AtissRoomOptions ao;
  ao.room_type = rt;
  ao.vocab = &cfg.vocab;
  ao.ceiling = cfg.default_ceiling;
  ao.wall_merge_turn_deg = cfg.wall_merge_turn_deg;
  ao.verify_mask = opt.verify_masks;
  ao.mask_extent = cfg.mask_extent;
  ao.mask_size = cfg.render_size;
  std::string parent = dir.find('/') == std::string::npos ? "." : dir.substr(0, dir.find_last_of('/'));
  if (path_exists(join_path(parent, "dataset_stats.txt")))
    ao.class_labels = read_stats_class_labels(join_path(parent, "dataset_stats.txt"));
  col.rep.candidates += 1;
  AtissRoomResult res = read_atiss_room(dir, ao);  // a single room: errors are fatal
  for (auto& w : res.warnings) col.rep.warnings.push_back(std::move(w));
  res.facts.n_source_objects = static_cast<int>(res.room.objects.size());
  res.facts.n_unmapped = 0;
  if (res.mask_agreement >= 0) col.rep.mask_agreement.push_back({res.room.uid, res.mask_agreement});
  LoadOptions strict_opt = opt;
  strict_opt.strict = true;
  Collector one{strict_opt, col.rep, {}, {}};
  one.offer(std::move(res.room), std::move(res.facts), dir, cfg, false);
  for (auto& r : one.rooms) col.rooms.push_back(std::move(r));
}

void load_canonical_files(const std::vector<std::string>& files, const LoadOptions& opt, Collector& col) {
  std::set<std::string> types;
  for (const auto& f : files) {
    std::vector<Room> rooms = read_rooms_file(f, nullptr);
    col.rep.candidates += rooms.size();
    for (auto& r : rooms) {
      std::string rt = canonical_room_type(r.room_type);
      if (!opt.room_type.empty() && rt != canonical_room_type(opt.room_type)) {
        col.rep.filtered.push_back({r.uid, "room type " + rt + " not selected"});
        continue;
      }
      r.room_type = rt;
      types.insert(rt);
      RoomFacts facts;
      size_t us = r.uid.find('_');
      if (us != std::string::npos) facts.room_id = r.uid.substr(us + 1);
      LoadOptions strict_opt = opt;
      strict_opt.strict = true;  // canonical files were validated whole already
      Collector one{strict_opt, col.rep, {}, col.uids};
      one.offer(std::move(r), std::move(facts), f, config_for(opt, rt), false);
      col.uids = std::move(one.uids);
      for (auto& x : one.rooms) col.rooms.push_back(std::move(x));
    }
  }
  col.rep.room_type = types.size() == 1 ? *types.begin() : "";
}

}  // namespace

std::string detect_room_format(const std::string& path) {
  if (!path_exists(path)) throw InputError(SourceLoc{path, 0, 0, ""}, "no such file or directory");
  if (is_directory(path)) {
    if (path_exists(join_path(path, "boxes.npz"))) return "atiss-room";
    bool has_room_dirs = false, has_json = false;
    std::string first_json;
    for (const auto& name : list_directory(path)) {
      std::string p = join_path(path, name);
      if (is_directory(p)) {
        if (path_exists(join_path(p, "boxes.npz"))) has_room_dirs = true;
      } else if (is_canonical_name(name)) {
        if (!has_json) first_json = p;
        has_json = true;
      }
    }
    if (has_room_dirs) return "atiss-tree";
    if (has_json) return sniff_json_file(first_json) == "3dfront" ? "3dfront" : "caslayout-dir";
    throw InputError(SourceLoc{path, 0, 0, ""},
                     "no rooms found: expected an ATISS tree (room folders with boxes.npz), an ATISS room folder, "
                     "or a folder of .json/.jsonl room files or 3D-FRONT house JSONs");
  }
  if (base_name(path) == "boxes.npz") return "atiss-room";
  if (is_canonical_name(path)) return sniff_json_file(path);
  throw InputError(SourceLoc{path, 0, 0, ""},
                   "unrecognised input: expected a directory, boxes.npz, or a .json/.jsonl file");
}

std::vector<Room> load_rooms(const std::string& path_in, const LoadOptions& opt, LoadReport* report) {
  check_split_option(opt.split);
  if (!opt.filter.empty() && opt.filter != "atiss")
    throw InputError(SourceLoc{"", 0, 0, "--filter"}, "expected \"atiss\", found \"" + opt.filter + "\"");
  LoadReport local;
  LoadReport& rep = report ? *report : local;
  rep = LoadReport{};
  std::string path = path_in;
  std::string fmt = detect_room_format(path);
  if (fmt == "atiss-room" && !is_directory(path))
    path = path.find('/') == std::string::npos ? "." : path.substr(0, path.find_last_of('/'));
  rep.format = fmt;
  Collector col{opt, rep, {}, {}};
  if (fmt == "atiss-tree") {
    load_atiss_tree(path, opt, col);
  } else if (fmt == "atiss-room") {
    load_atiss_room_dir(path, opt, col);
  } else if (fmt == "caslayout-json") {
    load_canonical_files({path}, opt, col);
  } else if (fmt == "caslayout-dir") {
    std::vector<std::string> files;
    for (const auto& name : list_directory(path))
      if (is_canonical_name(name) && !is_directory(join_path(path, name))) files.push_back(join_path(path, name));
    load_canonical_files(files, opt, col);
  } else if (fmt == "3dfront") {
    load_front_rooms(
        path, opt, rep,
        [&](Room r, RoomFacts facts, const std::string& source, const DataConfig& cfg) {
          col.offer(std::move(r), std::move(facts), source, cfg, false);
        },
        [&](const std::string& source, const std::string& why) { col.skip(source, why); });
  }
  return std::move(col.rooms);
}

}  // namespace caslayout::data
