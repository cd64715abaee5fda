#include "data/front_io.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numeric>
#include <set>

#include "core/error.h"
#include "data/csv_table.h"
#include "data/file_util.h"
#include "data/json_cursor.h"
#include "data/polygon.h"
#include "data/room_loader.h"
#include "data/vocab.h"

namespace caslayout::data {

namespace {

// Models.csv writes points as "x,y,z" with stray commas (",13.283,190.1,13.283").
std::array<double, 3> parse_point(const CsvTable& t, size_t row, size_t col) {
  std::array<double, 3> p{};
  const std::string& s = t.rows[row][col];
  size_t k = 0, i = 0;
  while (i < s.size()) {
    size_t j = s.find(',', i);
    if (j == std::string::npos) j = s.size();
    std::string tok = s.substr(i, j - i);
    i = j + 1;
    tok.erase(0, tok.find_first_not_of(" \t"));
    if (tok.empty()) continue;
    char* end = nullptr;
    double v = std::strtod(tok.c_str(), &end);
    if (k >= 3 || end == tok.c_str() || !std::isfinite(v))
      t.fail(row, t.header[col], "expected three numbers \"x,y,z\", found \"" + s + "\"");
    p[k++] = v;
  }
  if (k != 3) t.fail(row, t.header[col], "expected three numbers \"x,y,z\", found \"" + s + "\"");
  return p;
}

struct Mesh {
  std::string type;
  std::string construct;  // constructid, "" if none
  std::vector<double> xyz;
  std::vector<int64_t> faces;
};

struct Furniture {
  std::string jid, title;
  bool valid = false;
  double size_hint = 0;  // largest value of the entry's size / bbox fields, 0 if none
};

// Largest finite number anywhere in a (possibly nested) numeric array.
double max_number(const nlohmann::json& v) {
  double m = 0;
  if (v.is_number()) {
    double x = v.get<double>();
    return std::isfinite(x) ? std::fabs(x) : 0;
  }
  if (v.is_array())
    for (const auto& e : v) m = std::max(m, max_number(e));
  return m;
}

bool contains(const std::string& s, const char* sub) { return s.find(sub) != std::string::npos; }

enum class OpeningKind { None, Door, Window };
OpeningKind opening_kind(const std::string& mesh_type) {
  if (contains(mesh_type, "Door")) return OpeningKind::Door;
  if (contains(mesh_type, "Window")) return OpeningKind::Window;
  return OpeningKind::None;
}

// A door or window of the house: merged meshes reduced to a ground rectangle.
struct Opening {
  OpeningKind kind = OpeningKind::None;
  OrientedRect rect;
  double y_min = 0, y_max = 0;
};

struct Box3 {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  void add(const double* p) {
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
  }
  bool overlaps(const Box3& o, double tol) const {
    for (int k = 0; k < 3; ++k)
      if (lo[k] > o.hi[k] + tol || o.lo[k] > hi[k] + tol) return false;
    return true;
  }
};

std::vector<Opening> house_openings(const std::vector<const Mesh*>& meshes) {
  // Union-find: same kind and (same constructid or overlapping boxes).
  size_t n = meshes.size();
  std::vector<size_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  std::function<size_t(size_t)> find = [&](size_t i) { return parent[i] == i ? i : parent[i] = find(parent[i]); };
  std::vector<Box3> box(n);
  for (size_t i = 0; i < n; ++i)
    for (size_t v = 0; v + 2 < meshes[i]->xyz.size(); v += 3) box[i].add(&meshes[i]->xyz[v]);
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) {
      if (opening_kind(meshes[i]->type) != opening_kind(meshes[j]->type)) continue;
      bool same = !meshes[i]->construct.empty() && meshes[i]->construct == meshes[j]->construct;
      if (same || box[i].overlaps(box[j], 0.01)) parent[find(i)] = find(j);
    }
  std::map<size_t, std::vector<size_t>> groups;
  for (size_t i = 0; i < n; ++i) groups[find(i)].push_back(i);
  std::vector<Opening> out;
  for (const auto& [root, members] : groups) {
    Opening o;
    o.kind = opening_kind(meshes[root]->type);
    std::vector<Vec2> pts;
    o.y_min = 1e300, o.y_max = -1e300;
    for (size_t i : members)
      for (size_t v = 0; v + 2 < meshes[i]->xyz.size(); v += 3) {
        pts.push_back({meshes[i]->xyz[v], meshes[i]->xyz[v + 2]});
        o.y_min = std::min(o.y_min, meshes[i]->xyz[v + 1]);
        o.y_max = std::max(o.y_max, meshes[i]->xyz[v + 1]);
      }
    if (pts.size() < 3 || o.y_max <= o.y_min) continue;
    o.rect = min_area_rect(pts);
    if (o.rect.half_length <= 0.02) continue;  // a sliver, not an opening
    out.push_back(o);
  }
  return out;
}

// Snaps an opening onto the nearest wall line of a (world-frame, CCW) floor
// polygon; returns false when it does not sit on this room's boundary.
bool snap_opening(const Opening& o, const Polygon& poly, const Vec2& centre, Element* out) {
  const double kMaxTurn = std::sin(15.0 * M_PI / 180.0);
  double best_dist = 1e300;
  bool found = false;
  for (size_t k = 0, n = poly.size(); k < n; ++k) {
    const Vec2& p = poly[k];
    const Vec2& q = poly[(k + 1) % n];
    double len = std::hypot(q[0] - p[0], q[1] - p[1]);
    if (len < 1e-6) continue;
    Vec2 d = {(q[0] - p[0]) / len, (q[1] - p[1]) / len};
    Vec2 nrm = {-d[1], d[0]};  // inward for a counter-clockwise polygon
    if (std::fabs(o.rect.axis[0] * d[1] - o.rect.axis[1] * d[0]) > kMaxTurn) continue;
    double rel[2] = {o.rect.centre[0] - p[0], o.rect.centre[1] - p[1]};
    double dist = std::fabs(rel[0] * nrm[0] + rel[1] * nrm[1]);
    // The opening sits in the wall: its centre is within the wall's half
    // thickness (about its own half depth) of the floor boundary.
    if (dist > o.rect.half_depth + 0.15) continue;
    double tc = rel[0] * d[0] + rel[1] * d[1];
    double half = o.rect.half_length;
    double t0 = std::max(0.0, tc - half), t1 = std::min(len, tc + half);
    if (t1 - t0 < std::min(0.2, half)) continue;  // not along this edge
    if (dist < best_dist) {
      best_dist = dist;
      found = true;
      Element e;
      e.kind = o.kind == OpeningKind::Door ? ElementKind::Door : ElementKind::Window;
      double tm = 0.5 * (t0 + t1);
      e.obb.cx = p[0] + d[0] * tm - centre[0];
      e.obb.cy = p[1] + d[1] * tm - centre[1];
      e.obb.hx = 0.5 * (t1 - t0);
      e.obb.hy = 0;
      e.obb.cz = 0.5 * (o.y_min + o.y_max);
      e.obb.hz = 0.5 * (o.y_max - o.y_min);
      e.obb.theta = yaw_from_front(nrm[0], nrm[1]);
      *out = e;
    }
  }
  return found;
}

// Openings of one kind on the same wall line whose intervals overlap are one
// element (a door leaf and its frame exported without a constructid).
std::vector<Element> merge_openings(std::vector<Element> els) {
  bool merged = true;
  while (merged) {
    merged = false;
    for (size_t i = 0; i < els.size() && !merged; ++i)
      for (size_t j = i + 1; j < els.size() && !merged; ++j) {
        Element& a = els[i];
        Element& b = els[j];
        if (a.kind != b.kind || std::fabs(std::remainder(a.obb.theta - b.obb.theta, 2 * M_PI)) > 1e-6) continue;
        auto u = a.obb.axis_x();
        double off = (b.obb.cx - a.obb.cx) * (-u[1]) + (b.obb.cy - a.obb.cy) * u[0];
        if (std::fabs(off) > 1e-6) continue;
        double tb = (b.obb.cx - a.obb.cx) * u[0] + (b.obb.cy - a.obb.cy) * u[1];
        double lo = std::min(-a.obb.hx, tb - b.obb.hx), hi = std::max(a.obb.hx, tb + b.obb.hx);
        if (tb - b.obb.hx > a.obb.hx || tb + b.obb.hx < -a.obb.hx) continue;
        double zlo = std::min(a.obb.z_bottom(), b.obb.z_bottom()), zhi = std::max(a.obb.z_top(), b.obb.z_top());
        double mid = 0.5 * (lo + hi);
        a.obb.cx += u[0] * mid, a.obb.cy += u[1] * mid;
        a.obb.hx = 0.5 * (hi - lo);
        a.obb.cz = 0.5 * (zlo + zhi), a.obb.hz = 0.5 * (zhi - zlo);
        els.erase(els.begin() + static_cast<long>(j));
        merged = true;
      }
  }
  return els;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

ModelTables read_model_tables(const std::string& models_csv, const std::string& categories_csv) {
  ModelTables t;
  t.models_csv = models_csv;
  t.categories_csv = categories_csv;
  CsvTable m = read_csv(models_csv, true);
  size_t c_id = m.column("id"), c_min = m.column("minPoint"), c_max = m.column("maxPoint");
  for (size_t i = 0; i < m.rows.size(); ++i) {
    ModelInfo& info = t.models[m.rows[i][c_id]];
    info.min = parse_point(m, i, c_min);
    info.max = parse_point(m, i, c_max);
    for (int k = 0; k < 3; ++k)
      if (info.max[k] < info.min[k]) m.fail(i, "maxPoint", "maxPoint is below minPoint");
    info.has_bbox = true;
  }
  CsvTable c = read_csv(categories_csv, true);
  size_t c_mid = c.column("model_id"), c_cat = c.column("category");
  for (size_t i = 0; i < c.rows.size(); ++i) {
    ModelInfo& info = t.models[c.rows[i][c_mid]];
    info.category = c.rows[i][c_cat];
    info.has_category = true;
  }
  return t;
}

std::string front_room_family(const std::string& front_type, const std::string& wanted) {
  std::string t = lower(front_type);
  if (!wanted.empty()) {
    const char* key = wanted == "bedroom" ? "bed" : wanted == "livingroom" ? "living" : "dining";
    return contains(t, key) ? wanted : "";
  }
  if (contains(t, "bed")) return "bedroom";
  if (contains(t, "living")) return "livingroom";
  if (contains(t, "dining")) return "diningroom";
  return "";
}

double model_unit_scale(const ModelInfo& m, double hint) {
  double ext = 0;
  for (int k = 0; k < 3; ++k) ext = std::max(ext, m.max[k] - m.min[k]);
  if (hint > 0) return ext > 10 * hint ? 0.01 : 1.0;
  return ext > 20 ? 0.01 : 1.0;
}

double yaw_from_quaternion(double qx, double qy, double qz, double qw, bool* tilted) {
  double norm = std::sqrt(qx * qx + qy * qy + qz * qz + qw * qw);
  *tilted = norm > 0 && (std::fabs(qx) + std::fabs(qz)) / norm > 1e-3;
  if (*tilted) {
    // Yaw of the rotated local +z axis (the front).
    double fx = 2 * (qx * qz + qw * qy), fz = 1 - 2 * (qx * qx + qy * qy);
    return std::atan2(fx, fz);
  }
  double yaw = 2 * std::atan2(qy, qw);
  yaw = std::remainder(yaw, 2 * M_PI);  // [-pi, pi]
  if (yaw >= M_PI) yaw -= 2 * M_PI;
  return yaw;
}

std::vector<FrontRoomResult> read_front_house(const std::string& path, const ModelTables& tables,
                                              const FrontOptions& opt,
                                              std::vector<std::pair<std::string, std::string>>* bad,
                                              std::vector<std::pair<std::string, std::string>>* not_imported) {
  JsonCursor doc = JsonCursor::parse_file(path);
  std::string house = base_name(path);
  if (house.size() > 5 && house.compare(house.size() - 5, 5, ".json") == 0) house.resize(house.size() - 5);

  std::map<std::string, Furniture> furniture;
  JsonCursor fl = doc.at("furniture");
  for (size_t i = 0; i < fl.size(); ++i) {
    JsonCursor f = fl.at(i);
    Furniture x;
    x.jid = f.get_string("jid", "");
    x.title = f.has("title") && f.at("title").is_string() ? f.at("title").as_string() : "";
    x.valid = f.has("valid") && f.at("valid").raw().is_boolean() && f.at("valid").as_bool();
    if (f.has("bbox")) x.size_hint = std::max(x.size_hint, max_number(f.at("bbox").raw()));
    if (f.has("size")) x.size_hint = std::max(x.size_hint, max_number(f.at("size").raw()));
    furniture[f.at("uid").as_string()] = x;
  }
  std::map<std::string, Mesh> meshes;
  JsonCursor ml = doc.at("mesh");
  for (size_t i = 0; i < ml.size(); ++i) {
    JsonCursor m = ml.at(i);
    Mesh x;
    x.type = m.at("type").as_string();
    bool wanted = x.type == "Floor" || x.type == "Ceiling" || x.type == "WallInner" ||
                  opening_kind(x.type) != OpeningKind::None;
    if (!wanted) {
      meshes[m.at("uid").as_string()] = std::move(x);
      continue;
    }
    if (m.has("constructid") && !m.at("constructid").is_null()) {
      const auto& raw = m.at("constructid").raw();
      x.construct = raw.is_string() ? raw.get<std::string>() : raw.dump();
    }
    x.xyz = m.at("xyz").as_doubles();
    if (x.xyz.size() % 3 != 0) m.at("xyz").fail(detail::cat("expected a multiple of 3 coordinates, found ", x.xyz.size()));
    JsonCursor fc = m.at("faces");
    x.faces.reserve(fc.size());
    for (size_t k = 0; k < fc.size(); ++k) {
      int64_t idx = fc.at(k).as_int();
      if (idx < 0 || static_cast<size_t>(idx) >= x.xyz.size() / 3)
        fc.at(k).fail(detail::cat("face index ", idx, " out of range (", x.xyz.size() / 3, " vertices)"));
      x.faces.push_back(idx);
    }
    if (x.faces.size() % 3 != 0) fc.fail("expected a multiple of 3 face indices");
    meshes[m.at("uid").as_string()] = std::move(x);
  }
  // Openings of the whole house: a door between two rooms is listed in one of them.
  std::vector<const Mesh*> opening_meshes;
  for (const auto& [uid, m] : meshes)
    if (opening_kind(m.type) != OpeningKind::None && !m.xyz.empty()) opening_meshes.push_back(&m);
  std::vector<Opening> openings = house_openings(opening_meshes);
  int geometry_free_openings = 0;
  for (const auto& [uid, f] : furniture) {
    std::string t = lower(f.title);
    if (!f.valid && (t.rfind("door", 0) == 0 || t.rfind("window", 0) == 0)) ++geometry_free_openings;
  }

  std::vector<FrontRoomResult> out;
  JsonCursor rooms = doc.at("scene").at("room");
  for (size_t ri = 0; ri < rooms.size(); ++ri) {
    JsonCursor rc = rooms.at(ri);
    std::string type = rc.at("type").as_string();
    std::string inst = rc.at("instanceid").as_string();
    std::string uid = house + "_" + inst;
    std::string family = front_room_family(type, opt.room_type);
    if (family.empty()) {
      if (not_imported) not_imported->push_back({uid, "room type " + type + " is not bed/living/dining"});
      continue;
    }
    const DataConfig& cfg = opt.config ? *opt.config : builtin_data_config(family);
    try {
      FrontRoomResult res;
      Room& r = res.room;
      r.uid = uid;
      r.room_type = family;
      r.scene_type = lower(type);
      res.facts.room_id = inst;
      JsonCursor children = rc.at("children");
      std::vector<double> floor_xyz;
      std::vector<int64_t> floor_faces;
      double ceiling = 0, wall_top = 0;
      struct Child {
        const Furniture* f;
        std::array<double, 3> pos, scale;
        std::array<double, 4> rot;
        std::string pointer;
      };
      std::vector<Child> items;
      for (size_t ci = 0; ci < children.size(); ++ci) {
        JsonCursor ch = children.at(ci);
        std::string ref = ch.at("ref").as_string();
        auto mit = meshes.find(ref);
        if (mit != meshes.end()) {
          const Mesh& m = mit->second;
          if (m.type == "Floor") {
            int64_t base = static_cast<int64_t>(floor_xyz.size() / 3);
            floor_xyz.insert(floor_xyz.end(), m.xyz.begin(), m.xyz.end());
            for (int64_t f : m.faces) floor_faces.push_back(base + f);
          } else if (m.type == "Ceiling" || m.type == "WallInner") {
            double top = 0;
            for (size_t v = 1; v < m.xyz.size(); v += 3) top = std::max(top, m.xyz[v]);
            double& slot = m.type == "Ceiling" ? ceiling : wall_top;
            slot = std::max(slot, top);
          }
          continue;
        }
        auto fit = furniture.find(ref);
        if (fit == furniture.end() || !fit->second.valid) continue;
        auto pos = ch.at("pos").as_doubles(3), rot = ch.at("rot").as_doubles(4), sc = ch.at("scale").as_doubles(3);
        items.push_back({&fit->second, {pos[0], pos[1], pos[2]}, {sc[0], sc[1], sc[2]}, {rot[0], rot[1], rot[2], rot[3]},
                         ch.pointer()});
      }
      if (items.empty()) {
        if (not_imported) not_imported->push_back({uid, "no valid furniture"});
        continue;
      }
      if (floor_faces.empty()) throw InputError(SourceLoc{path, 0, 0, rc.pointer()}, "room has no Floor mesh");
      // Centre = bounding-box centre of the floor vertices (docs/design/data.md §7.2 step 6).
      double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
      for (size_t v = 0; v + 2 < floor_xyz.size(); v += 3)
        for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], floor_xyz[v + k]), hi[k] = std::max(hi[k], floor_xyz[v + k]);
      std::array<double, 3> centroid = {0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
      std::string problem, warning;
      // 3D-FRONT floors are several meshes with coordinates at 1e-4 m: weld at 1 mm.
      std::vector<Vec2> v2(floor_xyz.size() / 3);
      for (size_t i = 0; i < v2.size(); ++i) v2[i] = {floor_xyz[3 * i] - centroid[0], floor_xyz[3 * i + 2] - centroid[2]};
      std::vector<std::array<int64_t, 3>> f3(floor_faces.size() / 3);
      for (size_t i = 0; i < f3.size(); ++i) f3[i] = {floor_faces[3 * i], floor_faces[3 * i + 1], floor_faces[3 * i + 2]};
      // An exact outline when the floor meshes tile the room; otherwise (overlaid
      // decorative pieces, islands) the outline of their rasterised union.
      MeshLoops loops = boundary_loops(v2, f3, 1e-3);
      Polygon poly;
      double tri_area = triangles_area(v2, f3);
      if (loops.loops.size() == 1 && loops.problem.empty() &&
          std::fabs(std::fabs(signed_area(loops.loops[0])) - tri_area) <= 0.01 * tri_area) {
        poly = loops.loops[0];
      } else {
        poly = union_outline(v2, f3, 0.01);
        if (poly.empty())
          throw InputError(SourceLoc{path, 0, 0, rc.pointer()}, "the Floor meshes have no usable outline");
        res.warnings.push_back(detail::cat(uid, ": the Floor meshes overlap or are split (", loops.loops.size(),
                                           " boundary loops); the outline of their union is used"));
      }
      if (signed_area(poly) < 0) std::reverse(poly.begin(), poly.end());
      poly = merge_collinear(poly, cfg.wall_merge_turn_deg);
      std::string pp = polygon_problem(poly);
      if (!pp.empty()) throw InputError(SourceLoc{path, 0, 0, rc.pointer()}, "floor outline: " + pp);
      r.floor_polygon = poly;
      r.ceiling = ceiling > 0 ? ceiling - centroid[1] : wall_top > 0 ? wall_top - centroid[1] : cfg.default_ceiling;

      double smin = 1e300, smax = -1e300;
      for (const auto& it : items) {
        const Furniture& f = *it.f;
        res.facts.source_jids.push_back(f.jid);
        for (double s : it.scale) smin = std::min(smin, s), smax = std::max(smax, s);
        auto mi = tables.models.find(f.jid);
        std::string label;
        if (mi != tables.models.end() && mi->second.has_category) label = cfg.vocab.map_category(mi->second.category);
        if (mi == tables.models.end() || !mi->second.has_bbox) {
          res.warnings.push_back(uid + ": jid " + f.jid + " is not in " + tables.models_csv + " (object dropped)");
          label.clear();
        }
        if (label.empty()) {
          res.facts.n_unmapped = std::max(res.facts.n_unmapped, 0) + 1;
          continue;
        }
        const ModelInfo& m = mi->second;
        double unit = model_unit_scale(m, f.size_hint);
        bool tilted = false;
        double yaw = yaw_from_quaternion(it.rot[0], it.rot[1], it.rot[2], it.rot[3], &tilted);
        if (tilted) res.warnings.push_back(uid + ": " + it.pointer + " is not a pure yaw rotation; its front's yaw is used");
        double c[3], h[3];
        for (int k = 0; k < 3; ++k) {
          c[k] = 0.5 * (m.min[k] + m.max[k]) * unit * it.scale[k];
          h[k] = 0.5 * std::fabs((m.max[k] - m.min[k]) * unit * it.scale[k]);
        }
        // centroid = pos + R_y(yaw) (centre ⊙ scale); R_y maps local +z to (sin, cos).
        double cs = std::cos(yaw), sn = std::sin(yaw);
        double wx = it.pos[0] + c[0] * cs + c[2] * sn;
        double wy = it.pos[1] + c[1];
        double wz = it.pos[2] - c[0] * sn + c[2] * cs;
        Object o;
        o.label = label;
        o.jid = f.jid;
        o.obb.cx = wx - centroid[0];
        o.obb.cy = wz - centroid[2];
        o.obb.cz = wy - centroid[1];
        o.obb.hx = h[0], o.obb.hy = h[2], o.obb.hz = h[1];
        o.obb.theta = yaw;
        r.objects.push_back(std::move(o));
      }
      if (res.facts.n_unmapped < 0) res.facts.n_unmapped = 0;
      if (r.objects.empty()) {
        if (not_imported) not_imported->push_back({uid, "no furniture maps to a class of " + family});
        continue;
      }
      res.facts.n_source_objects = static_cast<int>(items.size());
      res.facts.scale_known = true;
      res.facts.min_scale = smin, res.facts.max_scale = smax;
      if (res.facts.n_unmapped > 0 && cfg.unmapped == UnmappedPolicy::RejectRoom)
        throw InputError(SourceLoc{path, 0, 0, rc.pointer()},
                         detail::cat(res.facts.n_unmapped, " objects have no class in ", cfg.vocab.source,
                                     " (unmapped_objects = reject_room)"));

      // Walls from the outline; doors and windows of the house snapped onto them.
      r.elements = walls_from_polygon(r.floor_polygon, r.ceiling);
      Polygon world = r.floor_polygon;
      for (auto& v : world) v[0] += centroid[0], v[1] += centroid[2];
      std::vector<Element> opens;
      for (const auto& o : openings) {
        Element e;
        if (snap_opening(o, world, {centroid[0], centroid[2]}, &e)) {
          e.obb.cz -= centroid[1];
          opens.push_back(e);
        }
      }
      for (const auto& e : merge_openings(opens)) r.elements.push_back(e);
      res.openings_without_geometry = geometry_free_openings;
      out.push_back(std::move(res));
    } catch (const InputError& e) {
      if (!bad) throw;
      bad->push_back({uid, e.what()});
    }
  }
  return out;
}

void load_front_rooms(const std::string& path, const LoadOptions& opt, LoadReport& rep,
                      const std::function<void(Room, RoomFacts, const std::string&, const DataConfig&)>& offer,
                      const std::function<void(const std::string&, const std::string&)>& skip) {
  if (opt.models_csv.empty() || opt.categories_csv.empty())
    throw InputError(SourceLoc{path, 0, 0, "--models-csv"},
                     "raw 3D-FRONT houses need the 3D-FUTURE tables: pass --models-csv Models.csv and "
                     "--categories-csv ModelCategoryMapping.csv");
  ModelTables tables = read_model_tables(opt.models_csv, opt.categories_csv);
  std::vector<std::string> files;
  if (is_directory(path)) {
    for (const auto& name : list_directory(path))
      if (name.size() > 5 && name.compare(name.size() - 5, 5, ".json") == 0) files.push_back(join_path(path, name));
  } else {
    files.push_back(path);
  }
  FrontOptions fo;
  fo.room_type = opt.room_type.empty() ? "" : canonical_room_type(opt.room_type);
  fo.config = opt.config;
  std::set<std::string> types;
  size_t done = 0;
  for (const auto& f : files) {
    if (opt.progress) std::cerr << "\r  house " << ++done << "/" << files.size() << std::flush;
    std::vector<std::pair<std::string, std::string>> bad, skipped_types;
    std::vector<FrontRoomResult> rooms;
    try {
      rooms = read_front_house(f, tables, fo, &bad, &skipped_types);
    } catch (const InputError& e) {
      skip(f, e.what());
      continue;
    }
    for (const auto& [uid, why] : skipped_types) rep.filtered.push_back({uid, why});
    for (const auto& [uid, why] : bad) skip(f + " (" + uid + ")", why);
    rep.candidates += rooms.size() + bad.size();
    if (!rooms.empty() && rooms[0].openings_without_geometry > 0)
      rep.warnings.push_back(detail::cat(f, ": ", rooms[0].openings_without_geometry,
                                         " door/window furniture entries have no mesh or model; they are not imported"));
    for (auto& res : rooms) {
      for (auto& w : res.warnings) rep.warnings.push_back(std::move(w));
      types.insert(res.room.room_type);
      const DataConfig& cfg = opt.config ? *opt.config : builtin_data_config(res.room.room_type);
      offer(std::move(res.room), std::move(res.facts), f, cfg);
    }
  }
  if (opt.progress && !files.empty()) std::cerr << "\n";
  rep.room_type = types.size() == 1 ? *types.begin() : "";
}

}  // namespace caslayout::data
