// `caslayout version`: the build's version and configuration.
#include <Eigen/Core>
#include <iostream>
#include <omp.h>

#include "cli/args.h"
#include "cli/command.h"
#include "train/distributed.h"

namespace caslayout::cli {
namespace {
int run_version(const std::vector<std::string>& args) {
  ArgParser p("version", "Print the caslayout version and build configuration.");
  if (!p.parse(args)) return 0;
  std::cout << "caslayout " << CASLAYOUT_VERSION << "\n"
            << "  eigen " << EIGEN_WORLD_VERSION << '.' << EIGEN_MAJOR_VERSION << '.'
            << EIGEN_MINOR_VERSION << ", simd: " << Eigen::SimdInstructionSetsInUse() << "\n"
            << "  openmp threads available: " << omp_get_max_threads() << "\n"
            << "  mpi data-parallel training: "
            << (train::Communicator::built_with_mpi() ? "built in (mpirun -np N caslayout train ...)"
                                                      : "not built (install libopenmpi-dev and rebuild)")
            << "\n";
  return 0;
}
}  // namespace
CL_COMMAND("version", "print the version and build configuration", run_version);
}  // namespace caslayout::cli
