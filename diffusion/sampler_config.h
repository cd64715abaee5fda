#pragma once
// Every knob of the samplers (docs/design/samplers.md §3-§6, §10) in one validated struct,
// plus named presets ("unipc", "dpm++2m", "ddpm", ...) for configs and the CLI.
// Defaults reproduce diffusers' current defaults, which docs/design/samplers.md §10 reads as
// the paper's settings; the per-kind spacing default is resolved by `Spacing::Auto`.
#include <limits>
#include <string>
#include <vector>

namespace caslayout::diffusion {

class Schedule;

enum class SamplerKind { Ddpm, Ddim, DpmSolverPP, UniPC };
enum class PredictionType { Epsilon, X0, V };  // what the model callback returns
enum class Spacing {
  Auto,  // Leading for DDPM/DDIM, Linspace for the multistep solvers
  Leading,
  Trailing,
  Linspace,
  LambdaUniform,  // diffusers use_lu_lambdas: N points uniform in λ over n = T-1..0, rounded
                  // timesteps
  Karras,         // diffusers use_karras_sigmas (ρ = 7), rounded timesteps
  LogSnr,  // original DPM-Solver "logSNR": N+1 continuous levels uniform in λ over n = T-1..0
};
enum class DdpmVariance { FixedSmall, FixedLarge };
enum class DpmSolverType { Midpoint, Heun };
enum class UniPcVariant { Bh1, Bh2 };
enum class FinalSigma { Zero, SigmaMin };  // multistep final target: σ = 0, or the level of n = 0

struct SamplerConfig {
  SamplerKind kind = SamplerKind::UniPC;
  int num_steps = 15;  // network evaluations (RePaint resampling adds more)
  int order = 2;       // DPM-Solver++ / UniPC order, 1..3
  Spacing spacing = Spacing::Auto;
  int steps_offset = 0;
  PredictionType prediction = PredictionType::Epsilon;
  bool clip_x0 = false;  // clip x0̂ to [-clip_range, clip_range] (diffusers DDPM/DDIM default on)
  double clip_range = 1.0;

  // DDPM
  DdpmVariance variance = DdpmVariance::FixedSmall;
  // DDIM
  double eta = 0.0;
  bool set_alpha_to_one = true;           // final ᾱ = 1 (else ᾱ of n = 0)
  bool ddim_prev_by_stride = false;       // diffusers quirk: prev = n - T/N whatever the spacing
  bool use_clipped_model_output = false;  // recompute ε from the clipped x0̂

  // DPM-Solver++ and UniPC
  FinalSigma final_sigma = FinalSigma::Zero;
  bool lower_order_final = true;
  bool euler_at_final = false;  // DPM-Solver++ only
  double lambda_min_clipped = -std::numeric_limits<double>::infinity();
  DpmSolverType dpm_solver_type = DpmSolverType::Midpoint;
  bool dpm3m_exact_d2 = false;  // doubles D2 to make 3M truly third order (§5)
  UniPcVariant unipc_variant = UniPcVariant::Bh2;
  bool corrector = true;               // UniC after every predictor but the last
  std::vector<int> disable_corrector;  // step indices whose corrector is skipped

  // RePaint resampling (DDPM/DDIM only): each step is taken `resample_count` times,
  // re-noising back to the step's start level between the passes (1 = off).
  int resample_count = 1;
};

// Throws InputError naming the field when the combination is invalid.
void validate(const SamplerConfig& config, const Schedule& schedule);

// Named presets, e.g. "ddpm", "ddpm-large", "ddim", "dpm++2m", "dpm++2m-heun", "dpm++3m",
// "unipc" (= unipc-2-bh2), "unipc-1-bh1" .. "unipc-3-bh2", "unip-2" (no corrector);
// num_steps is the preset's paper default and may be overridden. InputError if unknown.
SamplerConfig sampler_preset(const std::string& name);  // "dpmpp2m" = "dpm++2m"
std::vector<std::string> sampler_preset_names();
// One-line description, e.g. "unipc order 2 bh2, 15 steps, linspace, final zero".
std::string describe(const SamplerConfig& config);

std::string to_string(SamplerKind k);
std::string to_string(Spacing s);
std::string to_string(PredictionType p);
Spacing parse_spacing(const std::string& name);
PredictionType parse_prediction_type(const std::string& name);
FinalSigma parse_final_sigma(const std::string& name);
// Auto resolved for the kind.
Spacing resolved_spacing(const SamplerConfig& config);

}  // namespace caslayout::diffusion
