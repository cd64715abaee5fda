#include "data/npz_io.h"

#include "core/error.h"
#include "data/file_util.h"
#include "data/zip_archive.h"

namespace caslayout::data {

const NpyArray& NpzFile::get(const std::string& key) const {
  auto it = arrays.find(key);
  if (it == arrays.end()) {
    std::string present;
    for (const auto& k : order) present += (present.empty() ? "" : ", ") + k;
    throw InputError(SourceLoc{path, 0, 0, key}, "missing key \"" + key + "\" (keys present: " + present + ")");
  }
  return it->second;
}

NpzFile parse_npz(std::vector<uint8_t> bytes, const std::string& path) {
  ZipArchive zip(std::move(bytes), path);
  NpzFile f;
  f.path = path;
  for (const auto& m : zip.members()) {
    std::string key = m.name;
    if (key.size() > 4 && key.compare(key.size() - 4, 4, ".npy") == 0) key.resize(key.size() - 4);
    if (f.arrays.count(key))
      throw InputError(SourceLoc{path, 0, 0, m.name}, "duplicate member in the archive");
    f.arrays.emplace(key, parse_npy(zip.extract(m), path, m.name));
    f.order.push_back(key);
  }
  return f;
}

NpzFile read_npz(const std::string& path) { return parse_npz(read_binary_file(path, 1ull << 30), path); }

std::vector<uint8_t> write_npz(const std::vector<std::pair<std::string, NpyArray>>& arrays) {
  std::vector<std::pair<std::string, std::vector<uint8_t>>> members;
  for (const auto& [k, a] : arrays) members.emplace_back(k + ".npy", write_npy(a));
  return make_zip_stored(members);
}

}  // namespace caslayout::data
