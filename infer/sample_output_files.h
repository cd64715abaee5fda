#pragma once
// A set of output files committed together: every file is staged in memory,
// then written as PATH.tmp, and only when all temporaries are on disk are they
// renamed into place. A failure while writing removes the temporaries and the
// folders this commit created, so an unwritable or full disk leaves nothing
// behind. (A file that existed before and was already renamed over cannot be
// restored; renames only fail in practice when writes did too.)
#include <cstdint>
#include <string>
#include <vector>

namespace caslayout::infer {

class StagedFiles {
 public:
  // Paths are relative to the root given to commit(); "a/b.npz" stages folder "a".
  void add(const std::string& rel_path, std::vector<uint8_t> bytes);
  void add(const std::string& rel_path, const std::string& text);
  size_t size() const { return files_.size(); }
  uint64_t total_bytes() const;

  // Creates `root` (and the parents it needs) and the staged sub-folders, then
  // writes and renames. Returns the final paths in staging order. Throws
  // InputError naming the path that failed.
  std::vector<std::string> commit(const std::string& root) const;

 private:
  struct File {
    std::string rel;
    std::vector<uint8_t> bytes;
  };
  std::vector<File> files_;
};

}  // namespace caslayout::infer
