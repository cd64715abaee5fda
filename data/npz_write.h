#pragma once
// numpy .npz archives written deflate-compressed, as np.savez_compressed does
// (ATISS's boxes.npz are). data/npz_io.h writes the stored (np.savez) form;
// both read back with read_npz and np.load.
#include <string>
#include <utility>
#include <vector>

#include "data/npy_array.h"

namespace caslayout::data {

// Members "<key>.npy" in the given order, each raw-deflated at `level` (1..9).
// Requires: each member under 4 GiB (no zip64) and fewer than 65535 members.
std::vector<uint8_t> write_npz_compressed(const std::vector<std::pair<std::string, NpyArray>>& arrays, int level = 6);

}  // namespace caslayout::data
