#pragma once
// Where configs/relations/<type>.json (and other on-disk configs) may live: the
// working directory, then the binary's folder and its parent (build trees sit
// inside the source tree). One list for every command that reads such a config.
#include <string>
#include <vector>

namespace caslayout::cli {

std::vector<std::string> config_search_dirs();

}  // namespace caslayout::cli
