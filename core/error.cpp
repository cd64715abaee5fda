#include "core/error.h"

namespace caslayout {

std::string SourceLoc::str() const {
  std::ostringstream os;
  if (!file.empty()) {
    os << file;
    if (line > 0) {
      os << ':' << line;
      if (col > 0) os << ':' << col;
    }
  }
  if (!field.empty()) {
    if (!file.empty()) os << ": ";
    os << field;
  }
  return os.str();
}

static std::string with_loc(const SourceLoc& loc, const std::string& what) {
  std::string where = loc.str();
  return where.empty() ? what : where + ": " + what;
}

InputError::InputError(SourceLoc loc, const std::string& what)
    : std::runtime_error(with_loc(loc, what)), loc_(std::move(loc)) {}

namespace detail {
void throw_check(const char* expr, const char* file, int line, const std::string& msg) {
  std::ostringstream os;
  os << "internal error: check failed: " << expr << " at " << file << ':' << line;
  if (!msg.empty()) os << ": " << msg;
  throw InternalError(os.str());
}
}  // namespace detail

}  // namespace caslayout
