#include "data/json_cursor.h"

#include <algorithm>
#include <cmath>

#include "data/file_util.h"

namespace caslayout::data {

namespace {

std::string escape_pointer_token(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace

std::string json_excerpt(const nlohmann::json& v, size_t max_chars) {
  std::string s = v.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (s.size() > max_chars) s = s.substr(0, max_chars) + "...";
  return s;
}

JsonCursor JsonCursor::parse(const std::string& text, const std::string& file, int line_base) {
  auto ctx = std::make_shared<Context>();
  ctx->file = file;
  ctx->line = line_base;
  try {
    ctx->root = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // Byte offset -> line:col, so the user can jump to the spot.
    size_t byte = e.byte > 0 ? std::min<size_t>(e.byte - 1, text.size()) : 0;
    int line = 1, col = 1;
    for (size_t i = 0; i < byte; ++i) {
      if (text[i] == '\n') ++line, col = 1;
      else ++col;
    }
    std::string msg = e.what();
    // nlohmann prefixes "[json.exception.parse_error.101] parse error at line L, column C: ".
    size_t colon = msg.find(": ");
    if (colon != std::string::npos) msg = msg.substr(colon + 2);
    throw InputError(SourceLoc{file, line_base > 0 ? line_base : line, line_base > 0 ? 0 : col, ""},
                     "malformed JSON: " + msg);
  } catch (const nlohmann::json::exception& e) {
    // e.g. out_of_range 406 "number overflow parsing '1e999'".
    std::string msg = e.what();
    size_t close = msg.find("] ");
    if (close != std::string::npos) msg = msg.substr(close + 2);
    throw InputError(SourceLoc{file, line_base, 0, ""}, "bad JSON value: " + msg);
  }
  const nlohmann::json* root = &ctx->root;
  return JsonCursor(std::move(ctx), root, "");
}

JsonCursor JsonCursor::parse_file(const std::string& path) { return parse(read_text_file(path), path); }

SourceLoc JsonCursor::loc() const {
  return SourceLoc{ctx_->file, ctx_->line, 0, pointer_.empty() ? "/" : pointer_};
}

void JsonCursor::fail(const std::string& what) const { throw InputError(loc(), what); }

std::string JsonCursor::type_name() const {
  switch (value_->type()) {
    case nlohmann::json::value_t::null: return "null";
    case nlohmann::json::value_t::object: return "an object";
    case nlohmann::json::value_t::array: return "an array";
    case nlohmann::json::value_t::string: return "a string " + json_excerpt(*value_);
    case nlohmann::json::value_t::boolean: return "a boolean";
    case nlohmann::json::value_t::number_integer:
    case nlohmann::json::value_t::number_unsigned:
    case nlohmann::json::value_t::number_float: return "the number " + json_excerpt(*value_);
    default: return "a value of another type";
  }
}

bool JsonCursor::has(const std::string& key) const {
  return value_->is_object() && value_->find(key) != value_->end();
}

JsonCursor JsonCursor::at(const std::string& key) const {
  if (!value_->is_object()) fail("expected an object with key \"" + key + "\", found " + type_name());
  auto it = value_->find(key);
  if (it == value_->end()) fail("missing required key \"" + key + "\"");
  return JsonCursor(ctx_, &*it, pointer_ + "/" + escape_pointer_token(key));
}

size_t JsonCursor::size() const {
  if (!value_->is_array() && !value_->is_object())
    fail("expected an array or object, found " + type_name());
  return value_->size();
}

JsonCursor JsonCursor::at(size_t i) const {
  if (!value_->is_array()) fail("expected an array, found " + type_name());
  if (i >= value_->size()) fail(detail::cat("index ", i, " out of range (array has ", value_->size(), " entries)"));
  return JsonCursor(ctx_, &(*value_)[i], pointer_ + "/" + std::to_string(i));
}

std::vector<std::string> JsonCursor::keys() const {
  if (!value_->is_object()) fail("expected an object, found " + type_name());
  std::vector<std::string> k;
  for (auto it = value_->begin(); it != value_->end(); ++it) k.push_back(it.key());
  return k;
}

double JsonCursor::as_double() const {
  if (!value_->is_number()) fail("expected a number, found " + type_name());
  double v = value_->get<double>();
  if (!std::isfinite(v)) fail("expected a finite number, found " + json_excerpt(*value_));
  return v;
}

int64_t JsonCursor::as_int() const {
  if (value_->is_number_integer()) return value_->get<int64_t>();
  if (value_->is_number_float()) {
    double v = value_->get<double>();
    if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 9e15) return static_cast<int64_t>(v);
  }
  fail("expected an integer, found " + type_name());
}

bool JsonCursor::as_bool() const {
  if (!value_->is_boolean()) fail("expected true or false, found " + type_name());
  return value_->get<bool>();
}

std::string JsonCursor::as_string() const {
  if (!value_->is_string()) fail("expected a string, found " + type_name());
  return value_->get<std::string>();
}

std::vector<double> JsonCursor::as_doubles(size_t n) const {
  if (!value_->is_array())
    fail(n ? detail::cat("expected an array of ", n, " numbers, found ", type_name())
           : "expected an array of numbers, found " + type_name());
  if (n && value_->size() != n)
    fail(detail::cat("expected an array of ", n, " numbers, found ", value_->size(), " entries: ",
                     json_excerpt(*value_)));
  std::vector<double> out;
  out.reserve(value_->size());
  for (size_t i = 0; i < value_->size(); ++i) {
    const auto& e = (*value_)[i];
    if (!e.is_number())
      fail(detail::cat("expected numbers, entry ", i, " is ", json_excerpt(e), " in ", json_excerpt(*value_)));
    double v = e.get<double>();
    if (!std::isfinite(v)) fail(detail::cat("entry ", i, " is not finite: ", json_excerpt(*value_)));
    out.push_back(v);
  }
  return out;
}

std::vector<std::string> JsonCursor::as_strings() const {
  if (!value_->is_array()) fail("expected an array of strings, found " + type_name());
  std::vector<std::string> out;
  for (size_t i = 0; i < value_->size(); ++i) out.push_back(at(i).as_string());
  return out;
}

double JsonCursor::get_double(const std::string& key, double dflt) const {
  return has(key) ? at(key).as_double() : dflt;
}

std::string JsonCursor::get_string(const std::string& key, const std::string& dflt) const {
  return has(key) ? at(key).as_string() : dflt;
}

void JsonCursor::reject_unknown_keys(std::initializer_list<const char*> known) const {
  if (!value_->is_object()) fail("expected an object, found " + type_name());
  for (auto it = value_->begin(); it != value_->end(); ++it) {
    bool ok = false;
    std::string best;
    size_t best_d = 1000;
    for (const char* k : known) {
      if (it.key() == k) ok = true;
      size_t d = edit_distance(it.key(), k);
      if (d < best_d) best_d = d, best = k;
    }
    if (ok) continue;
    std::string hint = best_d <= 3 ? " (did you mean \"" + best + "\"?)" : "";
    std::string list;
    for (const char* k : known) list += (list.empty() ? "" : ", ") + std::string(k);
    fail("unknown key \"" + it.key() + "\"" + hint + "; allowed keys: " + list);
  }
}

}  // namespace caslayout::data
