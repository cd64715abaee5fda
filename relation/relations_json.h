#pragma once
// Internal helpers for the relation JSON files (configs, graph JSON, records):
// parsing with line:col errors, a strict object reader that tracks the JSON pointer
// of every field and rejects unknown keys, and atomic file writes.
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"

namespace caslayout::relation::detail {

// Throws InputError(source:line:col) on malformed JSON.
nlohmann::json parse_json_text(const std::string& text, const std::string& source);
// Throws InputError if the file cannot be read.
std::string read_text_file(const std::string& path);
// Writes path.tmp, then renames it over path.
void write_text_file_atomic(const std::string& path, const std::string& text);

std::string json_pointer_child(const std::string& ptr, const std::string& key);
std::string json_pointer_child(const std::string& ptr, size_t index);
// Short, printable rendering of a JSON value for messages.
std::string json_brief(const nlohmann::json& j);

// A JSON object read field by field. Every accessor records the key; finish()
// throws on keys that were never read (typos must not pass silently).
class JsonObject {
 public:
  JsonObject(const nlohmann::json& j, std::string source, std::string ptr);

  bool has(const std::string& key) const { return j_.contains(key); }
  const nlohmann::json& required(const std::string& key);
  // Optional fields keep *out when absent.
  void get(const std::string& key, double* out);
  void get(const std::string& key, bool* out);
  void get(const std::string& key, std::string* out);
  void get(const std::string& key, int* out);
  // Required fields.
  std::string get_string(const std::string& key);
  std::vector<std::string> get_strings(const std::string& key);
  JsonObject object(const std::string& key);
  // Accepts the key if present without reading it here (the caller reads it).
  void touch(const std::string& key) { used_.insert(key); }
  void finish() const;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  std::string pointer(const std::string& key) const { return json_pointer_child(ptr_, key); }
  const std::string& source() const { return source_; }
  const std::string& pointer() const { return ptr_; }

 private:
  const nlohmann::json& j_;
  std::string source_, ptr_;
  std::set<std::string> used_;
};

[[noreturn]] void fail_at(const std::string& source, const std::string& ptr,
                          const std::string& what);

}  // namespace caslayout::relation::detail
