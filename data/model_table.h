#pragma once
// 3D-FUTURE model retrieval by size: the models of a room type's classes
// (Models.csv boxes, ModelCategoryMapping.csv categories mapped by the
// vocabulary, docs/design/data.md §5.1 / §7.3), grouped by class, and the model whose half
// extents are nearest (L2, metres) to an object's box within its class — the
// rule ATISS uses to place meshes on generated boxes. The feature-code variant
// (nearest code within the class) is the train engineer's data/featcodes.h.
#include <array>
#include <map>
#include <string>
#include <vector>

#include "data/layout.h"

namespace caslayout::data {

struct Vocab;

struct ModelCandidate {
  std::string jid;
  std::array<double, 3> half{};  // half extents along the model's local (x, y up, z), metres
};

struct ModelTable {
  std::string source;  // Models.csv path
  std::string room_type;
  std::map<std::string, std::vector<ModelCandidate>> by_class;  // sorted by jid
  size_t n_models = 0;  // candidates over all classes
};

// Where the two CSVs are: `path` is a folder holding Models.csv and
// ModelCategoryMapping.csv, or the Models.csv file with
// ModelCategoryMapping.csv beside it. Throws InputError naming what is missing.
std::array<std::string, 2> model_table_files(const std::string& path);

// Reads the tables and keeps the models whose category maps to a class of
// `vocab`, skipping models without a box and jids of the data config's black
// list. Units: a box whose largest extent exceeds 20 is in centimetres
// (data::model_unit_scale without a hint).
ModelTable load_model_table(const std::string& path, const Vocab& vocab);

// The jid of the nearest model of `label` to the box's half extents
// (hx, hz, hy) = model (x, y, z); ties go to the smaller jid. "" when the class
// has no model.
std::string nearest_model_by_size(const ModelTable& t, const std::string& label, const Obb& box);

// Sets every object's jid by nearest_model_by_size; returns how many objects
// got none (their class has no model in the table).
int assign_models_by_size(Room* room, const ModelTable& t);

}  // namespace caslayout::data
