#pragma once
// Shared helpers of the train tests: the tiny fixture config (tests/fixtures/train)
// on the bundled sample bedrooms, and scratch directories under the build tree.
#include <filesystem>
#include <string>

#include "core/error.h"
#include "core/parallel.h"
#include "train/train_config.h"

namespace caslayout::train::testing {

inline std::string fixture(const std::string& name) {
  return std::string(CASLAYOUT_SOURCE_DIR) + "/tests/fixtures/train/" + name;
}

inline TrainConfig tiny_config() { return load_train_config(fixture("tiny_train.json")); }

// An empty directory under the build tree, removed first if present.
inline std::string scratch_dir(const std::string& name) {
  std::string d = std::string(CASLAYOUT_BINARY_DIR) + "/test_train_scratch/" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// The InputError message of loading the config at path, or "" when it loads.
inline std::string load_error(const std::string& path) {
  try {
    load_train_config(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// One thread for the bit-exact tests; restores the previous count.
struct OneThread {
  int prev = num_threads();
  OneThread() { set_num_threads(1); }
  ~OneThread() { set_num_threads(prev); }
};

}  // namespace caslayout::train::testing
