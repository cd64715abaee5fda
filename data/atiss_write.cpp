#include "data/atiss_write.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "data/data_config.h"
#include "data/image_io.h"
#include "data/npz_io.h"
#include "data/npz_write.h"
#include "data/polygon.h"
#include "data/raster.h"
#include "data/triangulate.h"
#include "data/vocab.h"

namespace caslayout::data {

namespace {

std::vector<std::string> column_labels(const Vocab& vocab, const AtissWriteOptions& opt) {
  if (!opt.class_labels.empty()) return opt.class_labels;
  std::vector<std::string> labels = vocab.classes;
  labels.push_back("start");
  labels.push_back("end");
  return labels;
}

[[noreturn]] void fail(const Room& r, const std::string& field, const std::string& what) {
  throw InputError(SourceLoc{"", 0, 0, field}, "room \"" + r.uid + "\": " + what);
}

void check_finite_obb(const Room& r, const Obb& b, const std::string& field) {
  for (double v : {b.cx, b.cy, b.cz, b.hx, b.hy, b.hz, b.theta})
    if (!std::isfinite(v)) fail(r, field, "non-finite number (NaN or inf)");
}

// ATISS order: translation [x, y_up, z] = [cx, cz, cy]; size [sx, sy_up, sz] = [hx, hz, hy].
void push_obb(const Obb& b, std::vector<float>* t, std::vector<float>* s, std::vector<float>* a) {
  t->insert(t->end(), {static_cast<float>(b.cx), static_cast<float>(b.cz), static_cast<float>(b.cy)});
  s->insert(s->end(), {static_cast<float>(b.hx), static_cast<float>(b.hz), static_cast<float>(b.hy)});
  a->push_back(static_cast<float>(b.theta));
}

}  // namespace

AtissRoomFiles atiss_room_files(const Room& room, const AtissWriteOptions& opt) {
  const Vocab& vocab = opt.vocab ? *opt.vocab : builtin_vocab(room.room_type);
  const DataConfig& cfg = builtin_data_config(room.room_type);
  const int mask_size = opt.mask_size > 0 ? opt.mask_size : cfg.render_size;
  const double extent = opt.mask_extent > 0 ? opt.mask_extent : cfg.mask_extent;
  const std::vector<std::string> labels = column_labels(vocab, opt);
  const int64_t C = static_cast<int64_t>(labels.size());

  std::string pp = polygon_problem(room.floor_polygon);
  if (!pp.empty()) fail(room, "/floor_polygon_xz", "the ATISS format needs a floor polygon: " + pp);

  const int64_t N = static_cast<int64_t>(room.objects.size());
  std::vector<float> onehot(static_cast<size_t>(N * C), 0.0f), tr, sz, an;
  std::vector<std::string> uids, jids;
  for (int64_t i = 0; i < N; ++i) {
    const Object& o = room.objects[i];
    const std::string field = "/objects/" + std::to_string(i);
    auto it = std::find(labels.begin(), labels.end(), o.label);
    if (it == labels.end() || o.label == "start" || o.label == "end")
      fail(room, field + "/label", "class \"" + o.label + "\" is not one of the " + room.room_type + " class labels");
    check_finite_obb(room, o.obb, field);
    onehot[static_cast<size_t>(i * C + (it - labels.begin()))] = 1.0f;
    push_obb(o.obb, &tr, &sz, &an);
    // Generated objects have no 3D-FRONT furniture uid; name the slot instead.
    uids.push_back("caslayout/" + std::to_string(i));
    jids.push_back(o.jid);
  }

  // Floor mesh: the polygon at height 0, triangulated; centroid 0 (the room frame is already centred).
  std::vector<double> verts;
  for (const auto& v : room.floor_polygon) verts.insert(verts.end(), {v[0], 0.0, v[1]});
  std::vector<int64_t> faces;
  for (const auto& t : triangulate_polygon(room.floor_polygon)) faces.insert(faces.end(), {t[0], t[1], t[2]});
  const int64_t V = static_cast<int64_t>(room.floor_polygon.size()), F = static_cast<int64_t>(faces.size() / 3);

  Mask mask = rasterize_floor(room.floor_polygon, mask_size, extent);

  std::vector<std::string> el_types;
  std::vector<float> el_t, el_s, el_a;
  for (size_t i = 0; i < room.elements.size(); ++i) {
    const Element& e = room.elements[i];
    if (e.kind == ElementKind::Wall) continue;  // walls follow from the floor polygon
    check_finite_obb(room, e.obb, "/elements/" + std::to_string(i));
    el_types.push_back(element_kind_name(e.kind));
    push_obb(e.obb, &el_t, &el_s, &el_a);
  }
  const int64_t E = static_cast<int64_t>(el_types.size());

  const std::string scene_type = room.scene_type.empty() ? room.room_type : room.scene_type;
  std::vector<std::pair<std::string, NpyArray>> arrays = {
      {"uids", make_npy_str({N}, uids)},
      {"jids", make_npy_str({N}, jids)},
      {"scene_id", make_npy_str({}, {opt.scene_id.empty() ? room.uid : opt.scene_id})},
      {"scene_uid", make_npy_str({}, {room.uid})},
      {"scene_type", make_npy_str({}, {scene_type})},
      {"json_path", make_npy_str({}, {""})},
      {"room_layout", make_npy_u1({mask_size, mask_size, 1}, mask.pixels)},
      {"floor_plan_vertices", make_npy_f8({V, 3}, verts)},
      {"floor_plan_faces", make_npy_i8({F, 3}, faces)},
      {"floor_plan_centroid", make_npy_f8({3}, {0.0, 0.0, 0.0})},
      {"class_labels", make_npy_f4({N, C}, onehot)},
      {"translations", make_npy_f4({N, 3}, tr)},
      {"sizes", make_npy_f4({N, 3}, sz)},
      {"angles", make_npy_f4({N, 1}, an)},
      {"caslayout_ceiling", make_npy_f8({}, {room.ceiling})},
      {"caslayout_element_types", make_npy_str({E}, el_types)},
      {"caslayout_element_translations", make_npy_f4({E, 3}, el_t)},
      {"caslayout_element_sizes", make_npy_f4({E, 3}, el_s)},
      {"caslayout_element_angles", make_npy_f4({E, 1}, el_a)},
  };
  AtissRoomFiles out;
  out.boxes_npz = opt.compress ? write_npz_compressed(arrays) : write_npz(arrays);
  Image img;
  img.width = img.height = mask_size;
  img.channels = 1;
  img.pixels = mask.pixels;
  out.room_mask_png = encode_png(img);
  return out;
}

std::string atiss_dataset_stats(const std::vector<Room>& rooms, const AtissWriteOptions& opt) {
  CL_CHECK(!rooms.empty(), "atiss_dataset_stats of no rooms");
  const Vocab& vocab = opt.vocab ? *opt.vocab : builtin_vocab(rooms[0].room_type);
  const double inf = INFINITY;
  std::array<double, 6> bt = {inf, inf, inf, -inf, -inf, -inf}, bs = bt;
  std::array<double, 2> ba = {inf, -inf};
  std::map<std::string, int64_t> counts;
  for (const auto& c : vocab.classes) counts[c] = 0;
  int64_t total = 0;
  for (const auto& r : rooms)
    for (const auto& o : r.objects) {
      const double t[3] = {o.obb.cx, o.obb.cz, o.obb.cy}, s[3] = {o.obb.hx, o.obb.hz, o.obb.hy};
      for (int k = 0; k < 3; ++k) {
        bt[k] = std::min(bt[k], t[k]), bt[k + 3] = std::max(bt[k + 3], t[k]);
        bs[k] = std::min(bs[k], s[k]), bs[k + 3] = std::max(bs[k + 3], s[k]);
      }
      ba[0] = std::min(ba[0], o.obb.theta), ba[1] = std::max(ba[1], o.obb.theta);
      ++counts[o.label];
      ++total;
    }
  if (total == 0) bt.fill(0), bs.fill(0), ba.fill(0);  // JSON has no infinity
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  j["bounds_translations"] = bt;
  j["bounds_sizes"] = bs;
  j["bounds_angles"] = ba;
  j["class_labels"] = column_labels(vocab, opt);
  j["object_types"] = vocab.classes;
  nlohmann::ordered_json freq = nlohmann::ordered_json::object();
  for (const auto& [c, n] : counts) freq[c] = total ? static_cast<double>(n) / total : 0.0;
  j["class_frequencies"] = freq;
  // Rank by count (ties alphabetical), as ATISS's class_order and count_furniture.
  std::vector<std::pair<std::string, int64_t>> ranked(counts.begin(), counts.end());
  std::stable_sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  nlohmann::ordered_json order = nlohmann::ordered_json::object(), count = nlohmann::ordered_json::array();
  for (size_t i = 0; i < ranked.size(); ++i) {
    order[ranked[i].first] = i;
    count.push_back({ranked[i].first, ranked[i].second});
  }
  j["class_order"] = order;
  j["count_furniture"] = count;
  return j.dump() + "\n";
}

}  // namespace caslayout::data
