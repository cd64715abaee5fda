#pragma once
// Whole-file reads with clear errors, and atomic writes (FILE.tmp then rename),
// so an interrupted command never leaves a half-written output behind.
#include <cstdint>
#include <string>
#include <vector>

namespace caslayout::data {

// Reads a file into memory. Throws InputError naming the path if it cannot be
// opened or is larger than max_bytes (a guard against reading a wrong, huge file).
std::string read_text_file(const std::string& path, uint64_t max_bytes = (1ull << 31));
std::vector<uint8_t> read_binary_file(const std::string& path, uint64_t max_bytes = (1ull << 31));

// Writes content to path.tmp, flushes, then renames over path. Throws InputError
// if the directory is not writable.
void write_file_atomic(const std::string& path, const std::string& content);
void write_file_atomic(const std::string& path, const std::vector<uint8_t>& content);

bool path_exists(const std::string& path);
bool is_directory(const std::string& path);
// Last path component ("a/b/c.json" -> "c.json"), ignoring a trailing '/'.
std::string base_name(const std::string& path);
std::string join_path(const std::string& dir, const std::string& name);
// Sorted names of the entries of a directory (no "." / ".."). Throws if unreadable.
std::vector<std::string> list_directory(const std::string& dir);

}  // namespace caslayout::data
