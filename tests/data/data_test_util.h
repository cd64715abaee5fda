#pragma once
// Shared helpers of the data tests: paths of the embedded samples and a
// per-test scratch directory. Tests read only the repository, never data outside it.
#include <filesystem>
#include <string>

namespace caslayout::data::test {

inline std::string source_dir() { return CASLAYOUT_SOURCE_DIR; }
inline std::string samples(const std::string& rel) { return source_dir() + "/samples/" + rel; }
inline std::string fixture(const std::string& rel) { return source_dir() + "/tests/fixtures/data/" + rel; }

// A fresh empty directory under the build tree.
inline std::string scratch_dir(const std::string& name) {
  std::filesystem::path p = std::filesystem::path(CASLAYOUT_BINARY_DIR) / "test_scratch" / "data" / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

}  // namespace caslayout::data::test
