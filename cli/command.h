#pragma once
// The subcommand registry of the `caslayout` binary. Each subcommand lives in its
// own cli/cmd_*.cpp and registers itself with CL_COMMAND; main.cpp dispatches on the
// longest registered prefix of the arguments ("bench ops", "data import", ...).
#include <functional>
#include <string>
#include <vector>

namespace caslayout::cli {

using CommandFn = std::function<int(const std::vector<std::string>& args)>;

struct Command {
  std::string path;     // words, e.g. "bench ops"
  std::string summary;  // one line for `caslayout --help`
  CommandFn run;        // receives the arguments after the path; returns the exit code
};

std::vector<Command>& command_registry();

struct CommandRegistrar {
  CommandRegistrar(std::string path, std::string summary, CommandFn fn);
};

}  // namespace caslayout::cli

#define CL_CLI_CAT2(a, b) a##b
#define CL_CLI_CAT(a, b) CL_CLI_CAT2(a, b)
// CL_COMMAND("bench ops", "GFLOP/s of the core ops beside plain Eigen", run_bench_ops);
#define CL_COMMAND(path, summary, fn) \
  static ::caslayout::cli::CommandRegistrar CL_CLI_CAT(cl_command_, __LINE__)(path, summary, fn)
