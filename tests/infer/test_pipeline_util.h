#pragma once
// Shared helpers of the infer tests: the tiny model set shipped in
// tests/fixtures/infer/tiny_set (trained by `caslayout train` on
// tests/fixtures/train/tiny_train.json: 30 steps per stage, d = 16), the bundled
// sample bedrooms, and scratch folders under the build tree.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "data/room_loader.h"
#include "infer/model_set.h"

namespace caslayout::infer::testing {

inline std::string tiny_set() { return std::string(CASLAYOUT_SOURCE_DIR) + "/tests/fixtures/infer/tiny_set"; }

inline const ModelSet& tiny_models() {
  static std::unique_ptr<ModelSet> ms = ModelSet::load(tiny_set());
  return *ms;
}

// The first `limit` bundled rooms of a type (samples/ssr3dfront/<type>) in one split.
inline std::vector<data::Room> sample_rooms(const std::string& type, const std::string& split, size_t limit) {
  data::LoadOptions lo;
  lo.room_type = type;
  lo.split = split;
  auto rooms = data::load_rooms(std::string(CASLAYOUT_SOURCE_DIR) + "/samples/ssr3dfront/" + type, lo);
  if (rooms.size() > limit) rooms.resize(limit);
  return rooms;
}

inline std::vector<data::Room> sample_bedrooms(const std::string& split, size_t limit) {
  return sample_rooms("bedroom", split, limit);
}

inline std::string scratch_dir(const std::string& name) {
  std::string d = std::string(CASLAYOUT_BINARY_DIR) + "/test_infer_scratch/" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// A copy of the tiny set to break.
inline std::string tiny_set_copy(const std::string& name) {
  std::string d = scratch_dir(name);
  std::filesystem::copy(tiny_set(), d, std::filesystem::copy_options::recursive);
  return d;
}

}  // namespace caslayout::infer::testing
