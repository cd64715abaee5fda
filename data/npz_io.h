#pragma once
// numpy .npz archives (np.savez / np.savez_compressed): a zip of .npy members.
#include <map>
#include <string>
#include <vector>

#include "data/npy_array.h"

namespace caslayout::data {

struct NpzFile {
  std::string path;
  std::map<std::string, NpyArray> arrays;  // key = member name without ".npy"
  std::vector<std::string> order;          // keys in archive order

  bool has(const std::string& key) const { return arrays.count(key) > 0; }
  // Throws InputError "missing key" naming the file and the keys present.
  const NpyArray& get(const std::string& key) const;
};

// Reads a whole .npz. Throws InputError on anything malformed.
NpzFile read_npz(const std::string& path);
NpzFile parse_npz(std::vector<uint8_t> bytes, const std::string& path);
// Writes stored (uncompressed) .npz bytes in the given key order.
std::vector<uint8_t> write_npz(const std::vector<std::pair<std::string, NpyArray>>& arrays);

}  // namespace caslayout::data
