#pragma once
// The files of configs/vocab and configs/data, compiled into the library at
// build time (data/embed_configs.cmake), keyed "vocab/bedroom.json",
// "data/atiss_black_list.txt" ... Users override them with explicit paths.
#include <map>
#include <string>

namespace caslayout::data {

const std::map<std::string, std::string>& embedded_config_files();

}  // namespace caslayout::data
