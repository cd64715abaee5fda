#pragma once
// A small, strict flag parser for subcommands: typed options, required
// positionals, generated --help, and a UsageError (exit code 2) that names the
// flag and what was expected. Unknown flags are errors, with a "did you mean".
#include <cstdint>
#include <string>
#include <vector>

#include "core/error.h"

namespace caslayout::cli {

// Bad command line: main() prints it with a pointer to --help and exits 2.
class UsageError : public InputError {
 public:
  explicit UsageError(const std::string& what) : InputError(what) {}
};

class ArgParser {
 public:
  ArgParser(std::string command, std::string description);

  void flag(const std::string& name, bool* out, const std::string& help);
  void option(const std::string& name, std::string* out, const std::string& metavar,
              const std::string& help);
  void option(const std::string& name, int* out, const std::string& metavar, const std::string& help);
  void option(const std::string& name, double* out, const std::string& metavar,
              const std::string& help);
  // Repeatable option collecting every value.
  void option(const std::string& name, std::vector<std::string>* out, const std::string& metavar,
              const std::string& help);
  void positional(const std::string& name, std::string* out, const std::string& help,
                  bool required = true);
  // Free text appended to --help (examples, notes).
  void epilog(const std::string& text) { epilog_ = text; }

  // Parses args. Returns false when --help was printed (the caller returns 0).
  // Throws UsageError on unknown flags, missing values, bad numbers, missing positionals.
  bool parse(const std::vector<std::string>& args);
  // True if the named option appeared on the command line.
  bool given(const std::string& name) const;
  std::string help() const;

 private:
  enum class Kind { Flag, String, Int, Double, List };
  struct Opt {
    std::string name, metavar, help;
    Kind kind;
    void* out;
    bool seen = false;
    std::string default_text;
  };
  struct Pos {
    std::string name, help;
    std::string* out;
    bool required;
  };
  Opt* find(const std::string& name);
  std::string command_, description_, epilog_;
  std::vector<Opt> opts_;
  std::vector<Pos> pos_;
};

// "50,200,500" -> {50, 200, 500}: integers >= min_value separated by commas (empty
// items skipped). Anything else is a UsageError naming `command` and `flag`.
std::vector<int64_t> parse_int_list(const std::string& text, const std::string& command, const std::string& flag,
                                    int64_t min_value);

}  // namespace caslayout::cli
