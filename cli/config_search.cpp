#include "cli/config_search.h"

#include <filesystem>

namespace caslayout::cli {

std::vector<std::string> config_search_dirs() {
  namespace fs = std::filesystem;
  std::vector<std::string> dirs = {"."};
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    dirs.push_back(exe.parent_path().string());
    dirs.push_back(exe.parent_path().parent_path().string());
  }
  return dirs;
}

}  // namespace caslayout::cli
