#include "cli/args.h"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <iostream>
#include <sstream>

namespace caslayout::cli {

namespace {
// Levenshtein distance, for "did you mean" hints on mistyped flags.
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

ArgParser::ArgParser(std::string command, std::string description)
    : command_(std::move(command)), description_(std::move(description)) {}

void ArgParser::flag(const std::string& name, bool* out, const std::string& help) {
  opts_.push_back({name, "", help, Kind::Flag, out, false, ""});
}
void ArgParser::option(const std::string& name, std::string* out, const std::string& metavar,
                       const std::string& help) {
  opts_.push_back({name, metavar, help, Kind::String, out, false, *out});
}
void ArgParser::option(const std::string& name, int* out, const std::string& metavar,
                       const std::string& help) {
  opts_.push_back({name, metavar, help, Kind::Int, out, false, std::to_string(*out)});
}
void ArgParser::option(const std::string& name, double* out, const std::string& metavar,
                       const std::string& help) {
  std::ostringstream os;
  os << *out;
  opts_.push_back({name, metavar, help, Kind::Double, out, false, os.str()});
}
void ArgParser::option(const std::string& name, std::vector<std::string>* out,
                       const std::string& metavar, const std::string& help) {
  opts_.push_back({name, metavar, help, Kind::List, out, false, ""});
}
void ArgParser::positional(const std::string& name, std::string* out, const std::string& help,
                           bool required) {
  pos_.push_back({name, help, out, required});
}

ArgParser::Opt* ArgParser::find(const std::string& name) {
  for (auto& o : opts_)
    if (o.name == name) return &o;
  return nullptr;
}

bool ArgParser::given(const std::string& name) const {
  for (const auto& o : opts_)
    if (o.name == name) return o.seen;
  return false;
}

std::string ArgParser::help() const {
  std::ostringstream os;
  os << "usage: caslayout " << command_;
  if (!opts_.empty()) os << " [options]";
  for (const auto& p : pos_) os << (p.required ? " " : " [") << p.name << (p.required ? "" : "]");
  os << "\n\n" << description_ << "\n";
  if (!pos_.empty()) {
    os << "\narguments:\n";
    for (const auto& p : pos_) os << "  " << p.name << "\n      " << p.help << "\n";
  }
  os << "\noptions:\n";
  for (const auto& o : opts_) {
    os << "  " << o.name;
    if (!o.metavar.empty()) os << ' ' << o.metavar;
    os << "\n      " << o.help;
    if (o.kind != Kind::Flag && o.kind != Kind::List && !o.default_text.empty())
      os << " (default: " << o.default_text << ")";
    os << "\n";
  }
  os << "  --help, -h\n      show this help and exit\n";
  if (!epilog_.empty()) os << "\n" << epilog_ << "\n";
  return os.str();
}

bool ArgParser::parse(const std::vector<std::string>& args) {
  size_t next_pos = 0;
  for (size_t i = 0; i < args.size(); ++i) {
    std::string a = args[i];
    if (a == "--help" || a == "-h") {
      std::cout << help();
      return false;
    }
    if (a.size() > 2 && a.rfind("--", 0) == 0) {
      std::string value;
      bool has_inline = false;
      auto eq = a.find('=');
      if (eq != std::string::npos) {
        value = a.substr(eq + 1);
        a = a.substr(0, eq);
        has_inline = true;
      }
      Opt* o = find(a);
      if (!o) {
        std::string best;
        size_t best_d = 4;
        for (const auto& c : opts_) {
          size_t d = edit_distance(a, c.name);
          if (d < best_d) best_d = d, best = c.name;
        }
        throw UsageError("caslayout " + command_ + ": unknown option " + a +
                         (best.empty() ? "" : " (did you mean " + best + "?)"));
      }
      o->seen = true;
      if (o->kind == Kind::Flag) {
        if (has_inline) throw UsageError("caslayout " + command_ + ": " + a + " takes no value");
        *static_cast<bool*>(o->out) = true;
        continue;
      }
      if (!has_inline) {
        if (i + 1 >= args.size())
          throw UsageError("caslayout " + command_ + ": " + a + " expects a value " + o->metavar);
        value = args[++i];
      }
      const std::string what = "caslayout " + command_ + ": " + a + " expects ";
      switch (o->kind) {
        case Kind::String: *static_cast<std::string*>(o->out) = value; break;
        case Kind::List: static_cast<std::vector<std::string>*>(o->out)->push_back(value); break;
        case Kind::Int: {
          errno = 0;
          char* end = nullptr;
          long v = std::strtol(value.c_str(), &end, 10);
          if (value.empty() || *end != '\0' || errno != 0 || v < -2147483647L || v > 2147483647L)
            throw UsageError(what + "an integer, got \"" + value + "\"");
          *static_cast<int*>(o->out) = static_cast<int>(v);
          break;
        }
        case Kind::Double: {
          errno = 0;
          char* end = nullptr;
          double v = std::strtod(value.c_str(), &end);
          if (value.empty() || *end != '\0' || errno != 0)
            throw UsageError(what + "a number, got \"" + value + "\"");
          *static_cast<double*>(o->out) = v;
          break;
        }
        case Kind::Flag: break;
      }
      continue;
    }
    if (next_pos >= pos_.size())
      throw UsageError("caslayout " + command_ + ": unexpected argument \"" + a + "\"");
    *pos_[next_pos++].out = a;
  }
  for (size_t p = next_pos; p < pos_.size(); ++p)
    if (pos_[p].required)
      throw UsageError("caslayout " + command_ + ": missing argument " + pos_[p].name);
  return true;
}

std::vector<int64_t> parse_int_list(const std::string& text, const std::string& command, const std::string& flag,
                                    int64_t min_value) {
  std::vector<int64_t> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    if (item.empty()) continue;
    char* end = nullptr;
    const long long v = std::strtoll(item.c_str(), &end, 10);
    if (*end != '\0' || v < min_value)
      throw UsageError(command + ": " + flag + " expects integers >= " + std::to_string(min_value) +
                       " separated by commas, got \"" + text + "\"");
    out.push_back(v);
  }
  return out;
}

}  // namespace caslayout::cli
