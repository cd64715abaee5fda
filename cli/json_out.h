#pragma once
// Atomic JSON output for CLI commands: write PATH.tmp, flush, rename.
#include <nlohmann/json.hpp>
#include <string>

namespace caslayout::cli {

// Throws InputError naming the path if it cannot be written.
void write_json_atomic(const std::string& path, const nlohmann::json& j);

}  // namespace caslayout::cli
