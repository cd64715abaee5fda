#include "infer/sample_output_files.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>

#include "core/error.h"

namespace caslayout::infer {

namespace fs = std::filesystem;

void StagedFiles::add(const std::string& rel_path, std::vector<uint8_t> bytes) {
  CL_CHECK(!rel_path.empty() && rel_path[0] != '/', "staged path must be relative: ", rel_path);
  for (const auto& f : files_) CL_CHECK(f.rel != rel_path, "file staged twice: ", rel_path);
  files_.push_back({rel_path, std::move(bytes)});
}

void StagedFiles::add(const std::string& rel_path, const std::string& text) {
  add(rel_path, std::vector<uint8_t>(text.begin(), text.end()));
}

uint64_t StagedFiles::total_bytes() const {
  uint64_t n = 0;
  for (const auto& f : files_) n += f.bytes.size();
  return n;
}

namespace {

// Creates `dir` and missing parents, recording each folder created (outermost
// first) so a failed commit can remove exactly those.
void make_dirs(const fs::path& dir, std::vector<fs::path>* created) {
  std::vector<fs::path> missing;
  std::error_code ec;
  for (fs::path p = dir; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    missing.push_back(p);
    if (p == p.parent_path()) break;
  }
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    if (!fs::create_directory(*it, ec) && ec)
      throw InputError(SourceLoc{it->string(), 0, 0, ""}, "cannot create the output folder: " + ec.message());
    created->push_back(*it);
  }
  if (!fs::is_directory(dir, ec))
    throw InputError(SourceLoc{dir.string(), 0, 0, ""}, "the output path exists and is not a folder");
}

void write_tmp(const std::string& tmp, const std::string& final_path, const std::vector<uint8_t>& bytes) {
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f)
    throw InputError(SourceLoc{final_path, 0, 0, ""}, std::string("cannot write (") + std::strerror(errno) + ")");
  bool ok = bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  ok = (std::fflush(f) == 0) && ok;
  ok = (std::fclose(f) == 0) && ok;
  if (!ok) {
    std::remove(tmp.c_str());
    throw InputError(SourceLoc{final_path, 0, 0, ""}, "write failed (disk full?)");
  }
}

}  // namespace

std::vector<std::string> StagedFiles::commit(const std::string& root) const {
  if (root.empty()) throw InputError(SourceLoc{"", 0, 0, "out_dir"}, "the output folder is empty");
  std::vector<fs::path> created;
  std::vector<std::string> tmps, finals;
  auto rollback = [&] {
    std::error_code ec;
    for (const auto& t : tmps) fs::remove(t, ec);
    for (auto it = created.rbegin(); it != created.rend(); ++it) fs::remove(*it, ec);  // only if empty
  };
  try {
    make_dirs(fs::path(root), &created);
    std::set<std::string> dirs;
    for (const auto& f : files_) {
      fs::path parent = fs::path(f.rel).parent_path();
      if (!parent.empty() && dirs.insert(parent.string()).second) make_dirs(fs::path(root) / parent, &created);
    }
    for (const auto& f : files_) {
      std::string final_path = (fs::path(root) / f.rel).string();
      std::string tmp = final_path + ".tmp";
      write_tmp(tmp, final_path, f.bytes);  // removes its own partial temporary on failure
      tmps.push_back(tmp);
      finals.push_back(final_path);
    }
    for (size_t i = 0; i < finals.size(); ++i) {
      std::error_code ec;
      fs::rename(tmps[i], finals[i], ec);
      if (ec) {
        // Undo the renames done so far, then the rest as usual.
        std::error_code ec2;
        for (size_t k = 0; k < i; ++k) fs::remove(finals[k], ec2);
        throw InputError(SourceLoc{finals[i], 0, 0, ""}, "cannot rename the temporary file: " + ec.message());
      }
    }
  } catch (...) {
    rollback();
    throw;
  }
  return finals;
}

}  // namespace caslayout::infer
