// caslayout: the one command-line binary. Dispatches to self-registered
// subcommands (cli/cmd_*.cpp) and maps errors to exit codes:
// 0 ok, 2 bad input (file, flag, config), 3 internal error (a bug), 130 interrupted.
#include <algorithm>
#include <iostream>
#include <map>
#include <sstream>

#include "cli/args.h"
#include "cli/command.h"
#include "core/error.h"

namespace caslayout::cli {

std::vector<Command>& command_registry() {
  static std::vector<Command> registry;
  return registry;
}

CommandRegistrar::CommandRegistrar(std::string path, std::string summary, CommandFn fn) {
  command_registry().push_back({std::move(path), std::move(summary), std::move(fn)});
}

namespace {

std::vector<std::string> split_words(const std::string& s) {
  std::istringstream is(s);
  std::vector<std::string> w;
  for (std::string x; is >> x;) w.push_back(x);
  return w;
}

void print_overview(std::ostream& os, const std::string& prefix = "") {
  auto cmds = command_registry();
  std::sort(cmds.begin(), cmds.end(), [](const Command& a, const Command& b) { return a.path < b.path; });
  os << "usage: caslayout <command> [options]   (caslayout <command> --help for details)\n\n"
     << "CasLayout: cascaded 3D indoor-layout diffusion, trained and sampled on the CPU.\n\n"
     << "commands:\n";
  size_t width = 0;
  for (const auto& c : cmds) width = std::max(width, c.path.size());
  for (const auto& c : cmds) {
    if (!prefix.empty() && c.path.rfind(prefix, 0) != 0) continue;
    os << "  " << c.path << std::string(width - c.path.size() + 2, ' ') << c.summary << "\n";
  }
}

}  // namespace
}  // namespace caslayout::cli

int main(int argc, char** argv) {
  using namespace caslayout;
  using namespace caslayout::cli;
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    print_overview(std::cout);
    return args.empty() ? 2 : 0;
  }
  if (args[0] == "--version") args[0] = "version";
  // Longest registered command path that prefixes the arguments.
  const Command* best = nullptr;
  size_t best_len = 0;
  for (const auto& c : command_registry()) {
    auto words = split_words(c.path);
    if (words.size() > args.size() || words.size() <= best_len) continue;
    if (std::equal(words.begin(), words.end(), args.begin())) best = &c, best_len = words.size();
  }
  if (!best) {
    // A group word alone ("caslayout bench") lists its subcommands.
    bool is_group = false;
    for (const auto& c : command_registry())
      if (c.path.rfind(args[0] + " ", 0) == 0) is_group = true;
    if (is_group) {
      print_overview(args.size() == 1 ? std::cout : std::cerr, args[0] + " ");
      if (args.size() == 1) return 0;
      std::cerr << "caslayout: unknown subcommand \"" << args[0] << ' ' << args[1] << "\"\n";
      return 2;
    }
    std::cerr << "caslayout: unknown command \"" << args[0] << "\" (see caslayout --help)\n";
    return 2;
  }
  std::vector<std::string> rest(args.begin() + static_cast<long>(best_len), args.end());
  try {
    return best->run(rest);
  } catch (const UsageError& e) {
    std::cerr << e.what() << "\n(see caslayout " << best->path << " --help)\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const InternalError& e) {
    std::cerr << e.what() << "\nThis is a bug in caslayout; please report it with the command line.\n";
    return 3;
  } catch (const std::bad_alloc&) {
    std::cerr << "error: out of memory\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "internal error: " << e.what() << "\n";
    return 3;
  }
}
