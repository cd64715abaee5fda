// `caslayout version`: the build's version and configuration.
#include <Eigen/Core>
#include <iostream>
#include <string>
#include <omp.h>

#include "cli/args.h"
#include "cli/command.h"
#include "core/cpu_features.h"
#include "core/ops/gemm_kernels.h"
#include "core/ops/simd_ops.h"
#include "core/pair_thread.h"
#include "train/distributed.h"

namespace caslayout::cli {
namespace {
// "avx2, generic": the GEMM kernel levels this CPU can run, widest first.
std::string kernel_levels() {
  std::string s;
  for (auto l : {gemm_kernels::Level::avx512, gemm_kernels::Level::avx2, gemm_kernels::Level::generic})
    if (gemm_kernels::cpu_supports(l)) s += std::string(s.empty() ? "" : ", ") + gemm_kernels::level_name(l);
  return s;
}

int run_version(const std::vector<std::string>& args) {
  ArgParser p("version", "Print the caslayout version and build configuration.");
  if (!p.parse(args)) return 0;
  std::cout << "caslayout " << CASLAYOUT_VERSION << "\n"
            << "  eigen " << EIGEN_WORLD_VERSION << '.' << EIGEN_MAJOR_VERSION << '.'
            << EIGEN_MINOR_VERSION << ", simd: " << Eigen::SimdInstructionSetsInUse() << "\n"
            << "  openmp threads available: " << omp_get_max_threads() << "\n"
            << "  cpu: " << (cpu_features().brand.empty() ? "unknown" : cpu_features().brand) << "\n"
            << "  gemm kernels: " << gemm_kernels::level_name() << " (this CPU runs: " << kernel_levels()
            << "; CASLAYOUT_KERNELS=<level> picks one)\n"
            << "  softmax / GELU / LayerNorm row kernels: " << simd_ops::table().name
            << " (generic: compiled with the build's flags, Eigen simd above; CASLAYOUT_SIMD_OPS=<level> overrides)\n"
            << "  batch-1 helper thread (GEMM column and attention head halves in a SerialRegion): "
            << (pair_enabled() ? "on with 2+ threads (CASLAYOUT_PAIR=0 turns it off)" : "off (CASLAYOUT_PAIR=0)") << "\n"
            << "  mpi data-parallel training: "
            << (train::Communicator::built_with_mpi() ? "built in (mpirun -np N caslayout train ...)"
                                                      : "not built (install libopenmpi-dev and rebuild)")
            << "\n";
  return 0;
}
}  // namespace
CL_COMMAND("version", "print the version and build configuration", run_version);
}  // namespace caslayout::cli
