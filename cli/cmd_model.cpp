// `caslayout model summary --config FILE`: builds every stage network of a model
// config and prints its parameter count per module.
#include <cstdio>
#include <iostream>

#include "cli/args.h"
#include "cli/command.h"
#include "core/rng.h"
#include "diffusion/denoiser.h"

namespace caslayout::cli {
namespace {

int run_model_summary(const std::vector<std::string>& args) {
  std::string config;
  int depth = 2;
  ArgParser p("model summary",
              "Builds the stage networks of a model config (configs/models/*.json) and prints the number\n"
              "of parameters of every module down to --depth, with each stage's total and the total of its\n"
              "transformer blocks (comparable with docs/design/cascade.md §3).");
  p.option("--config", &config, "FILE", "model config (required)");
  p.option("--depth", &depth, "K", "module depth to list");
  if (!p.parse(args)) return 0;
  if (config.empty()) throw UsageError("caslayout model summary: --config FILE is required");
  if (depth < 0) throw UsageError("caslayout model summary: --depth must be >= 0");
  diffusion::ModelConfig mc = diffusion::load_model_config(config);
  const auto& d = mc.denoiser;
  std::printf("%s: %s, V=%d, n_max=%lld, d=%lld, %d heads, %d blocks, GEGLU hidden %lld\n\n", config.c_str(),
              mc.room_type.c_str(), d.vocab_size, static_cast<long long>(d.n_max), static_cast<long long>(d.d_model),
              d.heads, d.blocks, static_cast<long long>(d.ffn_hidden));
  int64_t total = 0;
  for (diffusion::StageId id : mc.stages) {
    Rng rng(0);
    diffusion::StageDenoiser net(diffusion::stage_spec(id), d, rng);
    int64_t blocks = 0;
    for (const auto& [name, mod] : net.children())
      if (name == "blocks") blocks = mod->num_parameters();
    std::printf("== stage %s ==\n%s", diffusion::stage_name(id), net.summary_table(depth).c_str());
    std::printf("stage %s: %lld parameters (%.2f M), of which transformer blocks %lld\n\n", diffusion::stage_name(id),
                static_cast<long long>(net.num_parameters()), net.num_parameters() / 1e6,
                static_cast<long long>(blocks));
    total += net.num_parameters();
  }
  std::printf("all stages: %lld parameters (%.2f M)\n", static_cast<long long>(total), total / 1e6);
  return 0;
}

}  // namespace
CL_COMMAND("model summary", "parameter count per module of every stage network of a model config",
           run_model_summary);
}  // namespace caslayout::cli
