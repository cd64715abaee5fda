#include "relation/relations_json.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace caslayout::relation::detail {

using nlohmann::json;

namespace {
// nlohmann reports a byte offset; turn it into 1-based line:col.
void line_col(const std::string& text, size_t byte, int* line, int* col) {
  *line = 1;
  *col = 1;
  for (size_t i = 0; i < text.size() && i + 1 < byte; ++i) {
    if (text[i] == '\n') {
      ++*line;
      *col = 1;
    } else {
      ++*col;
    }
  }
}

const char* type_name(const json& j) {
  switch (j.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      return "a boolean";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float:
      return "a number";
    case json::value_t::string:
      return "a string";
    case json::value_t::array:
      return "an array";
    case json::value_t::object:
      return "an object";
    default:
      return "an unsupported value";
  }
}
}  // namespace

json parse_json_text(const std::string& text, const std::string& source) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    SourceLoc loc;
    loc.file = source;
    line_col(text, e.byte, &loc.line, &loc.col);
    std::string what = e.what();
    // Drop nlohmann's "[json.exception.parse_error.101] parse error at line 1, column 2: " prefix.
    auto p = what.find(": ");
    if (p != std::string::npos) what = what.substr(p + 2);
    throw InputError(loc, "malformed JSON: " + what);
  }
}

std::string read_text_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(SourceLoc{path, 0, 0, ""}, "cannot open file for reading");
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) throw InputError(SourceLoc{path, 0, 0, ""}, "read error");
  return ss.str();
}

void write_text_file_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw InputError(SourceLoc{tmp, 0, 0, ""}, "cannot open file for writing");
    f << text;
    f.flush();
    if (!f) {
      std::remove(tmp.c_str());
      throw InputError(SourceLoc{tmp, 0, 0, ""}, "write failed (disk full?)");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError(SourceLoc{path, 0, 0, ""}, "cannot rename " + tmp + " to the output path");
  }
}

std::string json_pointer_child(const std::string& ptr, const std::string& key) {
  std::string k;
  for (char c : key) {
    if (c == '~')
      k += "~0";
    else if (c == '/')
      k += "~1";
    else
      k += c;
  }
  return ptr + "/" + k;
}

std::string json_pointer_child(const std::string& ptr, size_t index) {
  return ptr + "/" + std::to_string(index);
}

std::string json_brief(const json& j) {
  std::string s = j.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

void fail_at(const std::string& source, const std::string& ptr, const std::string& what) {
  throw InputError(SourceLoc{source, 0, 0, ptr.empty() ? "/" : ptr}, what);
}

JsonObject::JsonObject(const json& j, std::string source, std::string ptr)
    : j_(j), source_(std::move(source)), ptr_(std::move(ptr)) {
  if (!j_.is_object())
    fail_at(source_, ptr_, std::string("expected an object, found ") + type_name(j_));
}

const json& JsonObject::required(const std::string& key) {
  used_.insert(key);
  auto it = j_.find(key);
  if (it == j_.end()) fail(key, "missing required field");
  return *it;
}

void JsonObject::fail(const std::string& key, const std::string& what) const {
  fail_at(source_, pointer(key), what);
}

void JsonObject::get(const std::string& key, double* out) {
  used_.insert(key);
  auto it = j_.find(key);
  if (it == j_.end()) return;
  if (!it->is_number())
    fail(key, std::string("expected a number, found ") + type_name(*it) + " " + json_brief(*it));
  double v = it->get<double>();
  if (!std::isfinite(v)) fail(key, "expected a finite number");
  *out = v;
}

void JsonObject::get(const std::string& key, int* out) {
  used_.insert(key);
  auto it = j_.find(key);
  if (it == j_.end()) return;
  if (!it->is_number_integer())
    fail(key, std::string("expected an integer, found ") + type_name(*it) + " " + json_brief(*it));
  *out = it->get<int>();
}

void JsonObject::get(const std::string& key, bool* out) {
  used_.insert(key);
  auto it = j_.find(key);
  if (it == j_.end()) return;
  if (!it->is_boolean())
    fail(key,
         std::string("expected true or false, found ") + type_name(*it) + " " + json_brief(*it));
  *out = it->get<bool>();
}

void JsonObject::get(const std::string& key, std::string* out) {
  used_.insert(key);
  auto it = j_.find(key);
  if (it == j_.end()) return;
  if (!it->is_string())
    fail(key, std::string("expected a string, found ") + type_name(*it) + " " + json_brief(*it));
  *out = it->get<std::string>();
}

std::string JsonObject::get_string(const std::string& key) {
  const json& v = required(key);
  if (!v.is_string())
    fail(key, std::string("expected a string, found ") + type_name(v) + " " + json_brief(v));
  return v.get<std::string>();
}

std::vector<std::string> JsonObject::get_strings(const std::string& key) {
  const json& v = required(key);
  if (!v.is_array()) fail(key, std::string("expected an array of strings, found ") + type_name(v));
  std::vector<std::string> out;
  for (size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_string())
      fail_at(source_, json_pointer_child(pointer(key), i),
              std::string("expected a string, found ") + type_name(v[i]) + " " + json_brief(v[i]));
    out.push_back(v[i].get<std::string>());
  }
  return out;
}

JsonObject JsonObject::object(const std::string& key) {
  const json& v = required(key);
  return JsonObject(v, source_, pointer(key));
}

void JsonObject::finish() const {
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    if (used_.count(it.key())) continue;
    std::string known;
    for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
    fail(it.key(), "unknown key \"" + it.key() + "\" (known keys here: " + known + ")");
  }
}

}  // namespace caslayout::relation::detail
