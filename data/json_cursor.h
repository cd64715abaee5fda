#pragma once
// JsonCursor: the only way data/ reads JSON. A cursor is a (value, file, JSON
// pointer) triple, so every typed accessor can throw an InputError that names
// the file, the JSON pointer and what was expected versus what was found
// (docs/design/style.md B9). Parse errors are reported as file:line:col.
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"

namespace caslayout::data {

class JsonCursor {
 public:
  // Parses text (a whole JSON document); file names the source in errors and
  // line_base shifts reported lines (JSON Lines: the line of the record).
  // Throws InputError on malformed JSON.
  static JsonCursor parse(const std::string& text, const std::string& file, int line_base = 0);
  // Reads and parses a file. Throws InputError if it cannot be read or parsed.
  static JsonCursor parse_file(const std::string& path);

  const std::string& file() const { return ctx_->file; }
  const std::string& pointer() const { return pointer_; }
  const nlohmann::json& raw() const { return *value_; }

  bool is_null() const { return value_->is_null(); }
  bool is_object() const { return value_->is_object(); }
  bool is_array() const { return value_->is_array(); }
  bool is_string() const { return value_->is_string(); }
  bool is_number() const { return value_->is_number(); }

  // Object access. at() requires the key; has() tests for it.
  bool has(const std::string& key) const;
  JsonCursor at(const std::string& key) const;
  // Array access (requires an array and i < size()).
  size_t size() const;  // array or object size; throws if neither
  JsonCursor at(size_t i) const;
  std::vector<std::string> keys() const;  // object keys in document order

  // Typed values. Numbers must be finite.
  double as_double() const;
  int64_t as_int() const;  // integral numbers only
  bool as_bool() const;
  std::string as_string() const;
  // A numeric array; n > 0 requires exactly n entries.
  std::vector<double> as_doubles(size_t n = 0) const;
  std::vector<std::string> as_strings() const;

  // Optional fields with defaults.
  double get_double(const std::string& key, double dflt) const;
  std::string get_string(const std::string& key, const std::string& dflt) const;

  // Throws if the object has a key outside `known`, with a "did you mean".
  void reject_unknown_keys(std::initializer_list<const char*> known) const;

  // Throws InputError at this cursor's location.
  [[noreturn]] void fail(const std::string& what) const;
  SourceLoc loc() const;

 private:
  struct Context {
    std::string file;
    int line = 0;  // JSON Lines record line, 0 for whole files
    nlohmann::json root;
  };
  JsonCursor(std::shared_ptr<const Context> ctx, const nlohmann::json* value, std::string pointer)
      : ctx_(std::move(ctx)), value_(value), pointer_(std::move(pointer)) {}
  std::string type_name() const;
  std::shared_ptr<const Context> ctx_;
  const nlohmann::json* value_;
  std::string pointer_;
};

// Short human description of a JSON value for messages: `[0.8, -0.1]`, `"abc"`.
std::string json_excerpt(const nlohmann::json& v, size_t max_chars = 60);

}  // namespace caslayout::data
