#pragma once
// 3D-FUTURE model ids for generated objects (write_samples' retrieval step):
// with a feature-code table (data/featcodes.h) the nearest code within the
// class when the object has codes, else the nearest size within the class;
// with the raw Models.csv tables (data/model_table.h) the nearest size.
#include <string>
#include <vector>

#include "data/featcodes.h"
#include "data/layout.h"
#include "data/model_table.h"
#include "data/vocab.h"

namespace caslayout::infer {

// One of the two table kinds, loaded from a path: a .json file is a
// feature-code table ("caslayout-featcodes"), anything else the Models.csv
// tables (a folder holding Models.csv + ModelCategoryMapping.csv, or Models.csv).
struct ModelLibrary {
  const data::FeatCodeTable* featcodes = nullptr;
  const data::ModelTable* sizes = nullptr;
  data::FeatCodeTable featcodes_owned;
  data::ModelTable sizes_owned;
};
void load_model_library(const std::string& path, const data::Vocab& vocab, ModelLibrary* lib);

struct RetrievalCounts {
  int by_code = 0, by_size = 0, missing = 0;  // missing: the class has no model in the table
};

// Sets the jid of every object that has none. codes (optional) is
// [sample][object] -> the object's feature codes (empty = none).
RetrievalCounts assign_model_ids(std::vector<data::Room>* samples, const ModelLibrary& lib,
                                 const std::vector<std::vector<std::vector<int>>>* codes);

}  // namespace caslayout::infer
