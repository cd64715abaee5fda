#include "diffusion/sampler_grid.h"

#include <cmath>

#include "core/error.h"

namespace caslayout::diffusion {

namespace {

int round_half_even(double v) { return int(std::nearbyint(v)); }

// numpy.linspace(0, stop, num)[j] (last entry exactly stop).
double linspace0(double stop, int num, int j) {
  if (num == 1) return 0;
  if (j == num - 1) return stop;
  return j * (stop / (num - 1));
}

void check_range(const std::vector<int>& ts, int num_train_steps, const char* what) {
  for (int t : ts)
    if (t < 0 || t >= num_train_steps)
      throw InputError(SourceLoc{"", 0, 0, "sampler.spacing"},
                       std::string(what) + " spacing produced timestep " + std::to_string(t) +
                           " outside [0, " + std::to_string(num_train_steps) +
                           ") (check num_steps/steps_offset)");
}

// Continuous grids of N levels uniform in log vs (LU, rho = 1) or in vs^(1/7) (Karras),
// from the level of n = T-1 down to n = 0; the network is told the rounded timestep.
std::vector<Level> sigma_grid(const Schedule& schedule, Spacing spacing, int n) {
  const int num_train = schedule.num_train_steps();
  const double vs_max = schedule.sigma(num_train - 1) / schedule.alpha(num_train - 1);
  const double vs_min = schedule.sigma(0) / schedule.alpha(0);
  std::vector<Level> levels;
  for (int k = 0; k < n; ++k) {
    const double ramp = linspace0(1.0, n, k);
    double vs;
    if (spacing == Spacing::LambdaUniform) {
      const double lmax = std::log(vs_max), lmin = std::log(vs_min);
      vs = std::exp(lmax + ramp * (lmin - lmax));
    } else {
      const double rho = 7.0;
      const double a = std::pow(vs_max, 1 / rho), b = std::pow(vs_min, 1 / rho);
      vs = std::pow(a + ramp * (b - a), rho);
    }
    const double t = std::nearbyint(schedule.timestep_from_vs(vs));
    levels.push_back(Schedule::level_from_vs(vs, t));
  }
  return levels;
}

}  // namespace

std::vector<int> single_step_timesteps(Spacing spacing, int num_train, int num_steps, int offset) {
  CL_CHECK(num_steps >= 1 && num_steps <= num_train, "num_steps ", num_steps, " for ", num_train,
           " training steps");
  std::vector<int> ts(num_steps);
  switch (spacing) {
    case Spacing::Auto:
    case Spacing::Leading: {
      const int r = num_train / num_steps;
      for (int k = 0; k < num_steps; ++k) ts[k] = r * (num_steps - 1 - k) + offset;
      break;
    }
    case Spacing::Trailing: {
      const double r = double(num_train) / num_steps;
      for (int k = 0; k < num_steps; ++k) ts[k] = round_half_even(num_train - k * r) - 1;
      break;
    }
    case Spacing::Linspace:
      for (int k = 0; k < num_steps; ++k)
        ts[k] = round_half_even(linspace0(num_train - 1, num_steps, num_steps - 1 - k));
      break;
    default:
      throw InputError(
          SourceLoc{"", 0, 0, "sampler.spacing"},
          to_string(spacing) + " is not a DDPM/DDIM spacing (leading, trailing, linspace)");
  }
  check_range(ts, num_train, to_string(spacing).c_str());
  return ts;
}

std::vector<int> multistep_timesteps(Spacing spacing, int num_train, int t_last, int num_steps,
                                     int offset) {
  CL_CHECK(num_steps >= 1 && t_last >= 1 && t_last <= num_train, "num_steps ", num_steps,
           ", t_last ", t_last);
  std::vector<int> ts(num_steps);
  switch (spacing) {
    case Spacing::Auto:
    case Spacing::Linspace:
      // N+1 points over [0, t_last-1], reversed, the final 0 dropped.
      for (int k = 0; k < num_steps; ++k)
        ts[k] = round_half_even(linspace0(t_last - 1, num_steps + 1, num_steps - k));
      break;
    case Spacing::Leading: {
      const int r = t_last / (num_steps + 1);
      for (int k = 0; k < num_steps; ++k) ts[k] = r * (num_steps - k) + offset;
      break;
    }
    case Spacing::Trailing: {
      const double r = double(num_train) / num_steps;
      for (int k = 0; k < num_steps; ++k) ts[k] = round_half_even(t_last - k * r) - 1;
      break;
    }
    default:
      throw InputError(
          SourceLoc{"", 0, 0, "sampler.spacing"},
          to_string(spacing) + " is not a timestep-list spacing (leading, trailing, linspace)");
  }
  check_range(ts, num_train, to_string(spacing).c_str());
  return ts;
}

SamplerGrid build_grid(const Schedule& schedule, const SamplerConfig& config) {
  validate(config, schedule);
  const int num_train = schedule.num_train_steps();
  const int num_steps = config.num_steps;
  const Spacing spacing = resolved_spacing(config);
  SamplerGrid g;

  if (config.kind == SamplerKind::Ddpm || config.kind == SamplerKind::Ddim) {
    const std::vector<int> ts =
        single_step_timesteps(spacing, num_train, num_steps, config.steps_offset);
    // DDPM always ends at the clean level; DDIM's set_alpha_to_one chooses clean or n = 0.
    const Level final_level = (config.kind == SamplerKind::Ddpm || config.set_alpha_to_one)
                                  ? Schedule::clean_level()
                                  : schedule.level(0);
    for (int k = 0; k < num_steps; ++k) {
      g.from.push_back(schedule.level(ts[k]));
      if (config.ddim_prev_by_stride) {
        const int prev = ts[k] - num_train / num_steps;
        g.to.push_back(prev >= 0 ? schedule.level(prev) : final_level);
      } else {
        g.to.push_back(k + 1 < num_steps ? schedule.level(ts[k + 1]) : final_level);
      }
    }
    return g;
  }

  const Level final_level =
      config.final_sigma == FinalSigma::Zero ? Schedule::clean_level() : schedule.level(0);
  if (spacing == Spacing::LambdaUniform || spacing == Spacing::Karras) {
    g.from = sigma_grid(schedule, spacing, num_steps);
  } else if (spacing == Spacing::LogSnr) {
    const double l_start = schedule.lambda(num_train - 1), l_end = schedule.lambda(0);
    for (int j = 0; j < num_steps; ++j) {
      if (j == 0) {
        g.from.push_back(schedule.level(num_train - 1));
        continue;
      }
      const double lam = l_start + j * ((l_end - l_start) / num_steps);
      const double vs = std::exp(-lam);
      g.from.push_back(Schedule::level_from_lambda(lam, schedule.timestep_from_vs(vs)));
    }
  } else {
    const int t_last = std::isfinite(config.lambda_min_clipped)
                           ? schedule.count_lambda_at_least(config.lambda_min_clipped)
                           : num_train;
    for (int t : multistep_timesteps(spacing, num_train, t_last, num_steps, config.steps_offset))
      g.from.push_back(schedule.level(t));
  }
  for (int k = 1; k < num_steps; ++k) g.to.push_back(g.from[k]);
  g.to.push_back(final_level);
  return g;
}

}  // namespace caslayout::diffusion
