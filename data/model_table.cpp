#include "data/model_table.h"

#include <algorithm>
#include <limits>

#include "core/error.h"
#include "data/data_config.h"
#include "data/file_util.h"
#include "data/front_io.h"
#include "data/vocab.h"

namespace caslayout::data {

std::array<std::string, 2> model_table_files(const std::string& path) {
  if (!path_exists(path))
    throw InputError(SourceLoc{path, 0, 0, "--model-table"}, "no such file or folder");
  std::string dir = path;
  std::string models = path;
  if (is_directory(path)) {
    models = join_path(path, "Models.csv");
  } else {
    size_t s = path.find_last_of('/');
    dir = s == std::string::npos ? "." : path.substr(0, s);
  }
  std::string cats = join_path(dir, "ModelCategoryMapping.csv");
  if (!path_exists(models))
    throw InputError(SourceLoc{models, 0, 0, "--model-table"},
                     "missing: expected the 3D-FUTURE Models.csv (a folder holding Models.csv and "
                     "ModelCategoryMapping.csv, or the Models.csv file)");
  if (!path_exists(cats))
    throw InputError(SourceLoc{cats, 0, 0, "--model-table"},
                     "missing: ModelCategoryMapping.csv must sit beside Models.csv");
  return {models, cats};
}

ModelTable load_model_table(const std::string& path, const Vocab& vocab) {
  auto files = model_table_files(path);
  ModelTables raw = read_model_tables(files[0], files[1]);
  const auto& black = builtin_data_config(vocab.room_type).filter.black_list;
  ModelTable t;
  t.source = files[0];
  t.room_type = vocab.room_type;
  for (const auto& [jid, info] : raw.models) {  // std::map: jid order
    if (!info.has_bbox || !info.has_category || black.count(jid)) continue;
    std::string label = vocab.map_category(info.category);
    if (label.empty()) continue;
    const double unit = model_unit_scale(info, 0);
    ModelCandidate c;
    c.jid = jid;
    for (int k = 0; k < 3; ++k) c.half[k] = 0.5 * (info.max[k] - info.min[k]) * unit;
    t.by_class[label].push_back(std::move(c));
    ++t.n_models;
  }
  return t;
}

std::string nearest_model_by_size(const ModelTable& t, const std::string& label, const Obb& box) {
  auto it = t.by_class.find(label);
  if (it == t.by_class.end()) return "";
  const double want[3] = {box.hx, box.hz, box.hy};
  double best = std::numeric_limits<double>::infinity();
  const std::string* best_jid = nullptr;
  for (const auto& c : it->second) {  // jid order, so the first minimum wins ties
    double d = 0;
    for (int k = 0; k < 3; ++k) d += (c.half[k] - want[k]) * (c.half[k] - want[k]);
    if (d < best) best = d, best_jid = &c.jid;
  }
  return best_jid ? *best_jid : "";
}

int assign_models_by_size(Room* room, const ModelTable& t) {
  int missing = 0;
  for (auto& o : room->objects) {
    o.jid = nearest_model_by_size(t, o.label, o.obb);
    missing += o.jid.empty();
  }
  return missing;
}

}  // namespace caslayout::data
