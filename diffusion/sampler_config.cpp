#include "diffusion/sampler_config.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "diffusion/schedule.h"

namespace caslayout::diffusion {

namespace {
InputError config_error(const std::string& field, const std::string& what) {
  return InputError(SourceLoc{"", 0, 0, "sampler." + field}, what);
}
bool is_multistep(SamplerKind k) {
  return k == SamplerKind::DpmSolverPP || k == SamplerKind::UniPC;
}
}  // namespace

std::string to_string(SamplerKind k) {
  switch (k) {
    case SamplerKind::Ddpm:
      return "ddpm";
    case SamplerKind::Ddim:
      return "ddim";
    case SamplerKind::DpmSolverPP:
      return "dpm++";
    case SamplerKind::UniPC:
      return "unipc";
  }
  return "?";
}

std::string to_string(Spacing s) {
  switch (s) {
    case Spacing::Auto:
      return "auto";
    case Spacing::Leading:
      return "leading";
    case Spacing::Trailing:
      return "trailing";
    case Spacing::Linspace:
      return "linspace";
    case Spacing::LambdaUniform:
      return "lu";
    case Spacing::Karras:
      return "karras";
    case Spacing::LogSnr:
      return "logsnr";
  }
  return "?";
}

std::string to_string(PredictionType p) {
  switch (p) {
    case PredictionType::Epsilon:
      return "epsilon";
    case PredictionType::X0:
      return "x0";
    case PredictionType::V:
      return "v";
  }
  return "?";
}

Spacing parse_spacing(const std::string& name) {
  for (Spacing s : {Spacing::Auto, Spacing::Leading, Spacing::Trailing, Spacing::Linspace,
                    Spacing::LambdaUniform, Spacing::Karras, Spacing::LogSnr})
    if (to_string(s) == name) return s;
  throw config_error(
      "spacing",
      "expected auto, leading, trailing, linspace, lu, karras or logsnr, got \"" + name + "\"");
}

PredictionType parse_prediction_type(const std::string& name) {
  if (name == "epsilon" || name == "eps") return PredictionType::Epsilon;
  if (name == "x0" || name == "sample") return PredictionType::X0;
  if (name == "v" || name == "v_prediction") return PredictionType::V;
  throw config_error("prediction", "expected epsilon, x0 or v, got \"" + name + "\"");
}

FinalSigma parse_final_sigma(const std::string& name) {
  if (name == "zero") return FinalSigma::Zero;
  if (name == "sigma_min") return FinalSigma::SigmaMin;
  throw config_error("final_sigma", "expected zero or sigma_min, got \"" + name + "\"");
}

Spacing resolved_spacing(const SamplerConfig& c) {
  if (c.spacing != Spacing::Auto) return c.spacing;
  return is_multistep(c.kind) ? Spacing::Linspace : Spacing::Leading;
}

void validate(const SamplerConfig& c, const Schedule& schedule) {
  const int num_train = schedule.num_train_steps();
  const Spacing sp = resolved_spacing(c);
  if (c.num_steps < 1)
    throw config_error("num_steps", "expected >= 1, got " + std::to_string(c.num_steps));
  if (c.num_steps > num_train)
    throw config_error("num_steps", "expected at most the " + std::to_string(num_train) +
                                        " training steps, got " + std::to_string(c.num_steps));
  if (c.clip_x0 && !(c.clip_range > 0))
    throw config_error("clip_range", "expected > 0, got " + std::to_string(c.clip_range));
  if (c.steps_offset < 0 || c.steps_offset >= num_train)
    throw config_error("steps_offset", "expected in [0, " + std::to_string(num_train) + "), got " +
                                           std::to_string(c.steps_offset));
  if (c.resample_count < 1)
    throw config_error("resample_count", "expected >= 1, got " + std::to_string(c.resample_count));
  if (is_multistep(c.kind)) {
    if (c.order < 1 || c.order > 3)
      throw config_error("order", "expected 1, 2 or 3, got " + std::to_string(c.order));
    if (c.resample_count != 1)
      throw config_error(
          "resample_count",
          "RePaint resampling invalidates the multistep history; use it with ddpm or ddim");
    if ((sp == Spacing::LambdaUniform || sp == Spacing::Karras) &&
        c.final_sigma == FinalSigma::SigmaMin)
      throw config_error("final_sigma",
                         "the " + to_string(sp) +
                             " grid already ends at n = 0; sigma_min would add a zero-length "
                             "step (use final_sigma zero)");
    const int t_last = std::isfinite(c.lambda_min_clipped)
                           ? schedule.count_lambda_at_least(c.lambda_min_clipped)
                           : num_train;
    if (t_last < c.num_steps + 1)
      throw config_error("lambda_min_clipped", "leaves " + std::to_string(t_last) +
                                                   " training levels, fewer than num_steps + 1");
    for (int i : c.disable_corrector)
      if (i < 0 || i >= c.num_steps)
        throw config_error("disable_corrector", "step index " + std::to_string(i) +
                                                    " outside [0, " + std::to_string(c.num_steps) +
                                                    ")");
  } else {
    if (sp == Spacing::LambdaUniform || sp == Spacing::Karras || sp == Spacing::LogSnr)
      throw config_error("spacing", to_string(sp) + " spacing is only for dpm++ and unipc; " +
                                        to_string(c.kind) + " takes leading, trailing or linspace");
    if (c.kind == SamplerKind::Ddim && !(c.eta >= 0 && c.eta <= 1))
      throw config_error("eta", "expected in [0, 1], got " + std::to_string(c.eta));
    if (c.ddim_prev_by_stride && c.kind != SamplerKind::Ddim)
      throw config_error("ddim_prev_by_stride", "applies to ddim only");
  }
}

std::vector<std::string> sampler_preset_names() {
  std::vector<std::string> names = {"ddpm",         "ddpm-large", "ddim",  "dpm++1", "dpm++2m",
                                    "dpm++2m-heun", "dpm++3m",    "unipc", "unip-2"};
  for (int order = 1; order <= 3; ++order)
    for (const char* v : {"bh1", "bh2"})
      names.push_back("unipc-" + std::to_string(order) + "-" + v);
  return names;
}

SamplerConfig sampler_preset(const std::string& requested) {
  // "dpmpp2m" spells "dpm++2m" without the '+' that shells and file names dislike.
  std::string name = requested;
  for (size_t p; (p = name.find("pp")) != std::string::npos;) name.replace(p, 2, "++");
  SamplerConfig c;
  if (name == "ddpm" || name == "ddpm-large") {
    c.kind = SamplerKind::Ddpm;
    c.num_steps = 1000;
    c.variance = name == "ddpm" ? DdpmVariance::FixedSmall : DdpmVariance::FixedLarge;
    return c;
  }
  if (name == "ddim") {
    c.kind = SamplerKind::Ddim;
    c.num_steps = 50;
    return c;
  }
  if (name == "dpm++1" || name == "dpm++2m" || name == "dpm++2m-heun" || name == "dpm++3m") {
    c.kind = SamplerKind::DpmSolverPP;
    c.num_steps = 25;
    c.order = name == "dpm++1" ? 1 : name == "dpm++3m" ? 3 : 2;
    c.dpm_solver_type = name == "dpm++2m-heun" ? DpmSolverType::Heun : DpmSolverType::Midpoint;
    return c;
  }
  c.kind = SamplerKind::UniPC;
  c.num_steps = 15;
  if (name == "unipc") return c;
  if (name == "unip-2") {
    c.corrector = false;
    return c;
  }
  if (name.size() == 11 && name.rfind("unipc-", 0) == 0 && name[6] >= '1' && name[6] <= '3' &&
      name[7] == '-' && (name.substr(8) == "bh1" || name.substr(8) == "bh2")) {
    c.order = name[6] - '0';
    c.unipc_variant = name.substr(8) == "bh1" ? UniPcVariant::Bh1 : UniPcVariant::Bh2;
    return c;
  }
  std::string known;
  for (const auto& n : sampler_preset_names()) known += (known.empty() ? "" : ", ") + n;
  throw config_error("name", "unknown sampler \"" + requested + "\" (known: " + known + ")");
}

std::string describe(const SamplerConfig& c) {
  std::ostringstream os;
  switch (c.kind) {
    case SamplerKind::Ddpm:
      os << "ddpm " << (c.variance == DdpmVariance::FixedSmall ? "fixed_small" : "fixed_large");
      break;
    case SamplerKind::Ddim:
      os << "ddim eta " << c.eta;
      break;
    case SamplerKind::DpmSolverPP:
      os << "dpm++ order " << c.order;
      if (c.order == 2)
        os << (c.dpm_solver_type == DpmSolverType::Midpoint ? " midpoint" : " heun");
      if (c.order == 3 && c.dpm3m_exact_d2) os << " exact-D2";
      break;
    case SamplerKind::UniPC:
      os << (c.corrector ? "unipc" : "unip") << " order " << c.order
         << (c.unipc_variant == UniPcVariant::Bh1 ? " bh1" : " bh2");
      break;
  }
  os << ", " << c.num_steps << " steps, " << to_string(resolved_spacing(c));
  if (is_multistep(c.kind))
    os << ", final " << (c.final_sigma == FinalSigma::Zero ? "zero" : "sigma_min");
  if (c.prediction != PredictionType::Epsilon) os << ", predicts " << to_string(c.prediction);
  if (c.clip_x0) os << ", clip " << c.clip_range;
  if (c.resample_count > 1) os << ", resample x" << c.resample_count;
  return os.str();
}

}  // namespace caslayout::diffusion
