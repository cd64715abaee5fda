#include "data/atiss_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "core/error.h"
#include "data/file_util.h"
#include "data/image_io.h"
#include "data/json_cursor.h"
#include "data/npz_io.h"
#include "data/polygon.h"
#include "data/vocab.h"

namespace caslayout::data {

namespace {

// float32 values widened to double print as 0.04500000178813934; keep the
// shortest decimal that reads back as the same float (0.045) instead, so the
// canonical JSON shows what the file meant.
double short_double(double v) {
  float f = static_cast<float>(v);
  if (!std::isfinite(f)) return v;
  char buf[32];
  for (int prec = 6; prec <= 9; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, static_cast<double>(f));
    if (std::strtof(buf, nullptr) == f) return std::strtod(buf, nullptr);
  }
  return static_cast<double>(f);
}

[[noreturn]] void bad(const std::string& file, const std::string& key, const std::string& what) {
  throw InputError(SourceLoc{file, 0, 0, key}, what);
}

// Checks dtype class and shape; dims < 0 match anything.
const NpyArray& expect(const NpzFile& z, const std::string& key, const char* kind, std::vector<int64_t> dims) {
  const NpyArray& a = z.get(key);
  bool ok_type = std::string(kind) == "float"  ? a.is_float()
                 : std::string(kind) == "int"  ? (a.dtype == DType::I4 || a.dtype == DType::I8)
                 : std::string(kind) == "str"  ? a.dtype == DType::Str
                 : std::string(kind) == "byte" ? (a.dtype == DType::U1 || a.dtype == DType::B1)
                                               : false;
  if (!ok_type) bad(z.path, key, std::string("expected a ") + kind + " array, found dtype " + a.descr);
  bool ok_shape = a.shape.size() == dims.size();
  for (size_t i = 0; ok_shape && i < dims.size(); ++i) ok_shape = dims[i] < 0 || a.shape[i] == dims[i];
  if (!ok_shape) {
    std::ostringstream want;
    want << '(';
    for (size_t i = 0; i < dims.size(); ++i) want << (i ? ", " : "") << (dims[i] < 0 ? "N" : std::to_string(dims[i]));
    if (dims.size() == 1) want << ',';
    want << ')';
    bad(z.path, key, "expected shape " + want.str() + ", found " + a.shape_str());
  }
  return a;
}

std::string scalar_string(const NpzFile& z, const std::string& key) {
  const NpyArray& a = z.get(key);
  if (a.dtype != DType::Str || a.numel() != 1)
    bad(z.path, key, "expected a 0-d string, found dtype " + a.descr + " shape " + a.shape_str());
  return a.to_strings()[0];
}

void check_finite(const std::vector<double>& v, const std::string& file, const std::string& key, size_t width) {
  for (size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      bad(file, key, detail::cat("non-finite value (NaN or inf) at row ", i / width, ", column ", i % width));
}

}  // namespace

Polygon floor_from_mesh(const std::vector<double>& xyz, const std::vector<int64_t>& faces,
                        const std::array<double, 3>& centroid, double merge_turn_deg, std::string* problem,
                        std::string* warning) {
  std::vector<Vec2> v2(xyz.size() / 3);
  for (size_t i = 0; i < v2.size(); ++i) v2[i] = {xyz[3 * i] - centroid[0], xyz[3 * i + 2] - centroid[2]};
  std::vector<std::array<int64_t, 3>> f(faces.size() / 3);
  for (size_t i = 0; i < f.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      int64_t idx = faces[3 * i + k];
      if (idx < 0 || idx >= static_cast<int64_t>(v2.size())) {
        *problem = detail::cat("face ", i, " refers to vertex ", idx, ", but there are ", v2.size(), " vertices");
        return {};
      }
      f[i][k] = idx;
    }
  }
  MeshLoops loops = boundary_loops(v2, f, 1e-6);
  if (loops.loops.empty()) {
    *problem = loops.problem.empty() ? "the floor mesh has no boundary (no triangles?)" : loops.problem;
    return {};
  }
  if (!loops.problem.empty()) *warning = loops.problem;
  if (loops.loops.size() > 1)
    *warning = detail::cat("the floor mesh has ", loops.loops.size(), " outlines; the largest is kept");
  Polygon p = loops.loops[0];
  if (signed_area(p) < 0) std::reverse(p.begin(), p.end());
  return merge_collinear(p, merge_turn_deg);
}

AtissRoomResult atiss_room_from_npz(const NpzFile& z, const std::string& uid_default, const AtissRoomOptions& opt) {
  const Vocab& vocab = opt.vocab ? *opt.vocab : builtin_vocab(opt.room_type);
  const std::string& npz_path = z.path;
  AtissRoomResult res;
  Room& r = res.room;
  r.room_type = opt.room_type;
  r.ceiling = opt.ceiling;
  r.uid = z.has("scene_uid") ? scalar_string(z, "scene_uid") : uid_default;
  if (z.has("scene_type")) r.scene_type = scalar_string(z, "scene_type");
  if (z.has("scene_id")) res.facts.room_id = scalar_string(z, "scene_id");

  // Labels: one-hot rows over class_labels (C = classes + start + end).
  std::vector<std::string> labels = opt.class_labels;
  if (labels.empty()) {
    labels = vocab.classes;
    labels.push_back("start");
    labels.push_back("end");
  }
  const int64_t C = static_cast<int64_t>(labels.size());
  const NpyArray& cl = z.get("class_labels");
  if (!cl.is_float() && !cl.is_integer())
    bad(npz_path, "class_labels", "expected a numeric one-hot array, found dtype " + cl.descr);
  if (cl.shape.size() != 2 || cl.shape[1] != C)
    bad(npz_path, "class_labels",
        detail::cat("expected shape (N, ", C, ") for the ", C, " class labels of ", r.room_type, ", found ",
                    cl.shape_str()));
  const int64_t N = cl.shape[0];
  const auto& tr = expect(z, "translations", "float", {N, 3});
  const auto& sz = expect(z, "sizes", "float", {N, 3});
  const NpyArray& an = z.get("angles");
  if (!an.is_float()) bad(npz_path, "angles", "expected a float array, found dtype " + an.descr);
  if (!((an.shape.size() == 2 && an.shape[0] == N && an.shape[1] == 1) || (an.shape.size() == 1 && an.shape[0] == N)))
    bad(npz_path, "angles", detail::cat("expected shape (", N, ", 1), found ", an.shape_str()));
  std::vector<std::string> jids;
  if (z.has("jids")) jids = expect(z, "jids", "str", {N}).to_strings();

  auto onehot = cl.to_doubles();
  auto t = tr.to_doubles(), s = sz.to_doubles(), a = an.to_doubles();
  check_finite(onehot, npz_path, "class_labels", static_cast<size_t>(C));
  check_finite(t, npz_path, "translations", 3);
  check_finite(s, npz_path, "sizes", 3);
  check_finite(a, npz_path, "angles", 1);
  for (int64_t i = 0; i < N; ++i) {
    int64_t hot = -1;
    for (int64_t k = 0; k < C; ++k) {
      double v = onehot[i * C + k];
      if (v == 1.0 && hot < 0) hot = k;
      else if (v != 0.0) hot = -2;
    }
    if (hot < 0)
      bad(npz_path, "class_labels", detail::cat("row ", i, " is not a one-hot vector"));
    const std::string& label = labels[hot];
    if (label == "start" || label == "end")
      bad(npz_path, "class_labels", detail::cat("row ", i, " marks \"", label, "\", not a furniture class"));
    if (vocab.class_index(label) < 0)
      bad(npz_path, "class_labels",
          detail::cat("row ", i, ": class \"", label, "\" is not in the ", r.room_type, " vocabulary (", vocab.source, ")"));
    Object o;
    o.label = label;
    if (!jids.empty()) o.jid = jids[i];
    o.obb.cx = short_double(t[3 * i]), o.obb.cz = short_double(t[3 * i + 1]), o.obb.cy = short_double(t[3 * i + 2]);
    o.obb.hx = short_double(s[3 * i]), o.obb.hz = short_double(s[3 * i + 1]), o.obb.hy = short_double(s[3 * i + 2]);
    o.obb.theta = short_double(a[i]);
    r.objects.push_back(std::move(o));
  }
  res.facts.source_jids = jids;

  // Floor: boundary of the floor mesh, relative to floor_plan_centroid.
  const auto& fv = expect(z, "floor_plan_vertices", "float", {-1, 3});
  const auto& ff = expect(z, "floor_plan_faces", "int", {-1, 3});
  const auto& fc = expect(z, "floor_plan_centroid", "float", {3});
  auto verts = fv.to_doubles(), cen = fc.to_doubles();
  check_finite(verts, npz_path, "floor_plan_vertices", 3);
  check_finite(cen, npz_path, "floor_plan_centroid", 3);
  std::string problem, warning;
  r.floor_polygon = floor_from_mesh(verts, ff.to_ints(), {cen[0], cen[1], cen[2]}, opt.wall_merge_turn_deg, &problem,
                                    &warning);
  if (!problem.empty()) bad(npz_path, "floor_plan_faces", problem);
  if (!warning.empty()) res.warnings.push_back(npz_path + ": floor_plan_faces: " + warning);
  std::string pp = polygon_problem(r.floor_polygon);
  if (!pp.empty()) bad(npz_path, "floor_plan_faces", "floor outline: " + pp);
  r.elements = walls_from_polygon(r.floor_polygon, r.ceiling);
  return res;
}

AtissRoomResult read_atiss_room(const std::string& dir, const AtissRoomOptions& opt) {
  AtissRoomResult res = atiss_room_from_npz(read_npz(join_path(dir, "boxes.npz")), base_name(dir), opt);
  Room& r = res.room;
  if (opt.verify_mask) {
    std::string png = join_path(dir, "room_mask.png");
    Image img = read_mask_png(png);
    if (img.width != opt.mask_size || img.height != opt.mask_size)
      throw InputError(SourceLoc{png, 0, 0, ""}, detail::cat("expected a ", opt.mask_size, "x", opt.mask_size,
                                                             " mask (render_size of the data config), found ",
                                                             img.width, "x", img.height));
    Mask ours = rasterize_floor(r.floor_polygon, img.width, opt.mask_extent);
    Mask theirs;
    theirs.size = img.width;
    theirs.pixels.resize(img.pixels.size());
    for (size_t i = 0; i < img.pixels.size(); ++i) theirs.pixels[i] = img.pixels[i] >= 128 ? 255 : 0;
    res.mask_agreement = mask_agreement(ours, theirs);
  }
  return res;
}

std::map<std::string, std::string> read_split_csv(const std::string& path) {
  std::string text = read_text_file(path);
  std::map<std::string, std::string> out;
  std::istringstream is(text);
  int ln = 0;
  for (std::string line; std::getline(is, line);) {
    ++ln;
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (line.empty()) continue;
    size_t comma = line.find(',');
    if (comma == std::string::npos || line.find(',', comma + 1) != std::string::npos)
      throw InputError(SourceLoc{path, ln, 0, ""}, "expected \"<room_id>,<split>\", found \"" + line + "\"");
    std::string id = line.substr(0, comma), split = line.substr(comma + 1);
    if (split != "train" && split != "val" && split != "test" && split != "overfit") {
      if (ln == 1) continue;  // a header line such as "room_id,split"
      throw InputError(SourceLoc{path, ln, 0, "split"},
                       "expected train, val, test or overfit, found \"" + split + "\"");
    }
    if (split == "overfit") continue;  // DiffuScene's extra row; not a split of ours
    out[id] = split;
  }
  return out;
}

std::vector<std::string> read_stats_class_labels(const std::string& path) {
  return JsonCursor::parse_file(path).at("class_labels").as_strings();
}

AtissTreeFiles scan_atiss_tree(const std::string& dir) {
  AtissTreeFiles t;
  for (const auto& name : list_directory(dir)) {
    std::string p = join_path(dir, name);
    if (is_directory(p)) {
      if (path_exists(join_path(p, "boxes.npz"))) t.room_dirs.push_back(p);
    } else if (name.size() > 24 && name.compare(name.size() - 24, 24, "_threed_front_splits.csv") == 0) {
      t.split_csv = p;
      t.room_type_hint = name.substr(0, name.size() - 24);
    } else if (name == "dataset_stats.txt") {
      t.stats = p;
    } else if (name == "room_manifest.csv") {
      t.manifest = p;
    }
  }
  return t;
}

}  // namespace caslayout::data
