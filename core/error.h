#pragma once
// Errors of caslayout, in two classes that are never mixed (docs/design/style.md B9):
//  - InternalError: a bug in caslayout (shape mismatch inside an op, impossible
//    state). Raised by CL_CHECK, which records the expression, file and line.
//  - InputError: the user's file, flag or config is wrong. It carries where
//    (file, line:col or JSON pointer / field) so the message can name it.
// Libraries throw; only the CLI's main() catches and maps to exit codes
// (2 = bad input, 3 = internal error).
#include <sstream>
#include <stdexcept>
#include <string>

namespace caslayout {

struct SourceLoc {
  std::string file;   // path of the offending file ("" for flags)
  int line = 0;       // 1-based, 0 = unknown
  int col = 0;        // 1-based, 0 = unknown
  std::string field;  // JSON pointer, CSV column, tensor name, flag ...
  std::string str() const;  // "file:line:col: field"
};

class InputError : public std::runtime_error {
 public:
  InputError(SourceLoc loc, const std::string& what);
  explicit InputError(const std::string& what) : InputError(SourceLoc{}, what) {}
  const SourceLoc& loc() const { return loc_; }

 private:
  SourceLoc loc_;
};

class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

namespace detail {
[[noreturn]] void throw_check(const char* expr, const char* file, int line, const std::string& msg);
template <typename... Args>
std::string cat(Args&&... args) {
  std::ostringstream os;
  ((os << args), ...);
  return os.str();
}
}  // namespace detail

}  // namespace caslayout

// Always-on invariant check: throws InternalError naming the expression and place.
#define CL_CHECK(cond, ...)                                                                 \
  do {                                                                                      \
    if (!(cond))                                                                            \
      ::caslayout::detail::throw_check(#cond, __FILE__, __LINE__,                           \
                                       ::caslayout::detail::cat(__VA_ARGS__)); \
  } while (0)

#ifndef NDEBUG
#define CL_DCHECK(cond, ...) CL_CHECK(cond, __VA_ARGS__)
#else
#define CL_DCHECK(cond, ...) \
  do {                       \
  } while (0)
#endif
