#pragma once
// Atomic JSON output for CLI commands: write PATH.tmp, flush, rename.
#include <nlohmann/json.hpp>
#include <string>

namespace caslayout::cli {

// Both throw InputError naming the path if it cannot be written.
void write_text_atomic(const std::string& path, const std::string& text);
void write_json_atomic(const std::string& path, const nlohmann::json& j);  // j.dump(2) + "\n"

}  // namespace caslayout::cli
