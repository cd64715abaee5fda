#pragma once
// Discrete-time VP noise schedules (docs/design/samplers.md §1-§2): the β table, the
// cumulative ᾱ and everything derived from it, kept in double precision whatever
// the scalar of the samplers. A `Level` is one noise level (α, σ, λ) together with
// the timestep the network is told at that level; samplers work on lists of levels
// so that continuous grids (λ-uniform, Karras) and the clean end (σ = 0) need no
// special types. Also: q_sample and the DDPM posterior coefficients.
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace caslayout::diffusion {

enum class BetaSchedule {
  Linear,        // β linear from beta_start to beta_end (DDPM, the paper's schedule)
  Cosine,        // diffusers "squaredcos_cap_v2" (docs/design/samplers.md §2.2)
  ScaledLinear,  // β = (linspace(sqrt(b0), sqrt(b1)))²
};

struct ScheduleConfig {
  BetaSchedule kind = BetaSchedule::Linear;
  int num_train_steps = 1000;  // number of training levels n = 0 .. num_train_steps-1
  double beta_start = 1e-4;
  double beta_end = 0.02;
  double cosine_offset = 0.008;  // s of the cosine schedule
  double max_beta = 0.999;       // cosine clip
};

// Parses "linear" / "cosine" / "scaled_linear"; InputError otherwise.
BetaSchedule parse_beta_schedule(const std::string& name);
std::string to_string(BetaSchedule kind);

// One noise level of the forward process x = alpha * x0 + sigma * eps.
struct Level {
  double timestep =
      -1;  // training index n given to the network (fractional on continuous grids); -1 = clean
  double alpha = 1;  // sqrt(ᾱ)
  double sigma = 0;  // sqrt(1 - ᾱ)
  double lambda =
      std::numeric_limits<double>::infinity();  // log(alpha) - log(sigma); +inf when clean
  double log_alpha_bar = 0;  // log ᾱ = 2 log alpha, kept separately for exact level ratios
  bool clean() const { return sigma == 0; }
};

// How a trained network expects its time input (a per-checkpoint setting, docs/design/samplers.md §11.14).
enum class TimeInput { Index, IndexOverT, IndexPlusOneOverT };
TimeInput parse_time_input(const std::string& name);  // "index", "index/T", "(index+1)/T"
std::string to_string(TimeInput t);
double network_time(TimeInput convention, double timestep, int num_train_steps);

class Schedule {
 public:
  explicit Schedule(const ScheduleConfig& config = {});

  const ScheduleConfig& config() const { return config_; }
  int num_train_steps() const { return config_.num_train_steps; }
  double beta(int n) const;
  double alpha_bar(int n) const;  // n = -1 gives 1 (clean)
  double alpha(int n) const;
  double sigma(int n) const;
  double lambda(int n) const;
  // The level of training index n, n in [-1, num_train_steps); -1 is the clean level.
  Level level(int n) const;
  // A continuous level from the VE sigma vs = sigma/alpha (vs = 0 gives the clean level).
  static Level level_from_vs(double vs, double timestep);
  static Level level_from_lambda(double lambda, double timestep);
  static Level clean_level() { return Level{}; }
  // Fractional training index whose log(vs) interpolates linearly to log(vs)
  // (diffusers' _sigma_to_t); clamped to [0, num_train_steps - 1].
  double timestep_from_vs(double vs) const;
  // Number of training levels with lambda >= lambda_min (diffusers' lambda_min_clipped truncation).
  int count_lambda_at_least(double lambda_min) const;

 private:
  ScheduleConfig config_;
  std::vector<double> beta_, log_alpha_bar_, log_vs_;
};

// x_t = alpha_n x0 + sigma_n eps, elementwise over n_elem values (one level for all).
template <typename S>
void q_sample(const Level& level, const S* x0, const S* eps, S* x_t, size_t n_elem) {
  const S a = static_cast<S>(level.alpha), s = static_cast<S>(level.sigma);
  for (size_t i = 0; i < n_elem; ++i) x_t[i] = a * x0[i] + s * eps[i];
}

// DDPM posterior q(x_p | x_t, x0) for a step between two levels t (noisier) and p:
// mean = c0 * x0 + ct * x_t, variance = posterior_var (docs/design/samplers.md §3), and the
// step's effective beta' = 1 - ᾱ_t/ᾱ_p.
struct Posterior {
  double c0, ct, posterior_var, beta;
};
Posterior ddpm_posterior(const Level& t, const Level& p);

}  // namespace caslayout::diffusion
