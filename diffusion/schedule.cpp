#include "diffusion/schedule.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/math_constants.h"

namespace caslayout::diffusion {

namespace {

// numpy.linspace(start, stop, num)[k]: k * step + start, the last value exactly stop.
double linspace_at(double start, double stop, int num, int k) {
  if (num == 1) return start;
  if (k == num - 1) return stop;
  return k * ((stop - start) / (num - 1)) + start;
}
}  // namespace

BetaSchedule parse_beta_schedule(const std::string& name) {
  if (name == "linear") return BetaSchedule::Linear;
  if (name == "cosine" || name == "squaredcos_cap_v2") return BetaSchedule::Cosine;
  if (name == "scaled_linear") return BetaSchedule::ScaledLinear;
  throw InputError(SourceLoc{"", 0, 0, "beta_schedule"},
                   "expected linear, cosine or scaled_linear, got \"" + name + "\"");
}

std::string to_string(BetaSchedule kind) {
  switch (kind) {
    case BetaSchedule::Linear:
      return "linear";
    case BetaSchedule::Cosine:
      return "cosine";
    case BetaSchedule::ScaledLinear:
      return "scaled_linear";
  }
  return "?";
}

TimeInput parse_time_input(const std::string& name) {
  if (name == "index") return TimeInput::Index;
  if (name == "index/T") return TimeInput::IndexOverT;
  if (name == "(index+1)/T") return TimeInput::IndexPlusOneOverT;
  throw InputError(SourceLoc{"", 0, 0, "time_input"},
                   "expected index, index/T or (index+1)/T, got \"" + name + "\"");
}

std::string to_string(TimeInput t) {
  switch (t) {
    case TimeInput::Index:
      return "index";
    case TimeInput::IndexOverT:
      return "index/T";
    case TimeInput::IndexPlusOneOverT:
      return "(index+1)/T";
  }
  return "?";
}

double network_time(TimeInput convention, double timestep, int num_train_steps) {
  switch (convention) {
    case TimeInput::Index:
      return timestep;
    case TimeInput::IndexOverT:
      return timestep / num_train_steps;
    case TimeInput::IndexPlusOneOverT:
      return (timestep + 1) / num_train_steps;
  }
  return timestep;
}

Schedule::Schedule(const ScheduleConfig& config) : config_(config) {
  const int num_train = config.num_train_steps;
  if (num_train < 2)
    throw InputError(SourceLoc{"", 0, 0, "num_train_steps"},
                     "expected at least 2 training steps, got " + std::to_string(num_train));
  if (config.kind != BetaSchedule::Cosine &&
      !(config.beta_start > 0 && config.beta_end < 1 && config.beta_start <= config.beta_end))
    throw InputError(SourceLoc{"", 0, 0, "beta_start/beta_end"},
                     "expected 0 < beta_start <= beta_end < 1, got " +
                         std::to_string(config.beta_start) + " / " +
                         std::to_string(config.beta_end));
  beta_.resize(num_train);
  for (int n = 0; n < num_train; ++n) {
    switch (config.kind) {
      case BetaSchedule::Linear:
        beta_[n] = linspace_at(config.beta_start, config.beta_end, num_train, n);
        break;
      case BetaSchedule::ScaledLinear: {
        double r =
            linspace_at(std::sqrt(config.beta_start), std::sqrt(config.beta_end), num_train, n);
        beta_[n] = r * r;
        break;
      }
      case BetaSchedule::Cosine: {
        auto f = [&](double u) {
          double c = std::cos((u + config.cosine_offset) / (1 + config.cosine_offset) * kPi / 2);
          return c * c;
        };
        beta_[n] =
            std::min(1 - f(double(n + 1) / num_train) / f(double(n) / num_train), config.max_beta);
        break;
      }
    }
  }
  // ᾱ = exp(cumsum(log1p(-β))): no loss of the small 1 - ᾱ near n = 0 (docs/design/samplers.md §1).
  log_alpha_bar_.resize(num_train);
  log_vs_.resize(num_train);
  double acc = 0;
  for (int n = 0; n < num_train; ++n) {
    CL_CHECK(beta_[n] > 0 && beta_[n] < 1, "beta_", n, " = ", beta_[n]);
    acc += std::log1p(-beta_[n]);
    log_alpha_bar_[n] = acc;
    log_vs_[n] = 0.5 * (std::log(-std::expm1(acc)) - acc);  // log(σ/α) = -λ
  }
}

double Schedule::beta(int n) const {
  CL_CHECK(n >= 0 && n < num_train_steps(), "n = ", n);
  return beta_[n];
}
double Schedule::alpha_bar(int n) const { return n < 0 ? 1.0 : std::exp(level(n).log_alpha_bar); }
double Schedule::alpha(int n) const { return level(n).alpha; }
double Schedule::sigma(int n) const { return level(n).sigma; }
double Schedule::lambda(int n) const { return level(n).lambda; }

Level Schedule::level(int n) const {
  CL_CHECK(n >= -1 && n < num_train_steps(), "training index ", n, " outside [-1, ",
           num_train_steps(), ")");
  if (n < 0) return clean_level();
  Level l;
  l.timestep = n;
  l.log_alpha_bar = log_alpha_bar_[n];
  l.alpha = std::exp(0.5 * log_alpha_bar_[n]);
  l.sigma = std::sqrt(-std::expm1(log_alpha_bar_[n]));
  l.lambda = -log_vs_[n];
  return l;
}

Level Schedule::level_from_vs(double vs, double timestep) {
  CL_CHECK(vs >= 0 && std::isfinite(vs), "vs = ", vs);
  if (vs == 0) return clean_level();
  Level l;
  l.timestep = timestep;
  // α = 1/sqrt(1 + vs²), σ = vs α; log ᾱ = -log1p(vs²).
  l.log_alpha_bar = -std::log1p(vs * vs);
  l.alpha = 1 / std::sqrt(1 + vs * vs);
  l.sigma = vs * l.alpha;
  l.lambda = -std::log(vs);
  return l;
}

Level Schedule::level_from_lambda(double lambda, double timestep) {
  if (lambda == std::numeric_limits<double>::infinity()) return clean_level();
  return level_from_vs(std::exp(-lambda), timestep);
}

double Schedule::timestep_from_vs(double vs) const {
  const int num_train = num_train_steps();
  const double ls = std::log(std::max(vs, 1e-10));
  // log_vs_ increases with n: low = last index with log_vs_ <= ls (0 if none), capped at T-2.
  int low = int(std::upper_bound(log_vs_.begin(), log_vs_.end(), ls) - log_vs_.begin()) - 1;
  low = std::clamp(low, 0, num_train - 2);
  double w = (log_vs_[low] - ls) / (log_vs_[low] - log_vs_[low + 1]);
  w = std::clamp(w, 0.0, 1.0);
  return (1 - w) * low + w * (low + 1);
}

int Schedule::count_lambda_at_least(double lambda_min) const {
  int count = 0;
  for (double lv : log_vs_) count += (-lv >= lambda_min);
  return count;
}

Posterior ddpm_posterior(const Level& t, const Level& p) {
  CL_CHECK(!t.clean(), "posterior from the clean level");
  // α' = ᾱ_t/ᾱ_p, β' = 1 - α' (expm1 keeps β' exact for neighbouring levels).
  const double log_ratio = t.log_alpha_bar - p.log_alpha_bar;
  const double beta = -std::expm1(log_ratio);
  const double var_t = t.sigma * t.sigma, var_p = p.sigma * p.sigma;
  Posterior post;
  post.beta = beta;
  post.c0 = p.alpha * beta / var_t;
  post.ct = std::exp(0.5 * log_ratio) * var_p / var_t;
  post.posterior_var = std::max(var_p / var_t * beta, 1e-20);
  return post;
}

}  // namespace caslayout::diffusion
