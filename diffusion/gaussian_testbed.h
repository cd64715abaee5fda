#pragma once
// The exactly solvable Gaussian test bed of docs/design/samplers.md §9: exact models for data
// x0 ~ N(μ, Σ) (any prediction type, optionally conditioned on known coordinates
// held clean), closed forms, and exact output laws of a whole sampling pipeline.
//
// Exact output law: with such a model every sampler, conditioning hook and damped
// guidance step is affine in the start state and in every normal draw, so the
// output is Gaussian with mean A m_T + c and covariance A V_T Aᵀ + Σ_j g_j g_jᵀ.
// `exact_output_law` obtains A, c and every g_j by running the pipeline once on a
// batch of probes: probe 0 starts at m_T with all draws zero, probe 1+d at m_T + e_d,
// and one probe per scalar normal draw sees a 1 in exactly that draw. No
// Monte-Carlo noise, so stochastic samplers can be tested to 1e-9.
#include <Eigen/Dense>
#include <cstddef>
#include <functional>
#include <memory>
#include <vector>

#include "diffusion/sampler.h"
#include "diffusion/sampler_config.h"
#include "diffusion/schedule.h"

namespace caslayout::diffusion {

// Where the exact model reads the noise level from: the level the solver passes
// (continuous grids) or the schedule at the rounded timestep (what a network sees).
enum class GaussianTime { Level, Timestep };

class GaussianModel {
 public:
  // Data N(mu, cov) over dims = mu.size() coordinates; the state is batch x dims.
  // known: coordinates the caller holds clean (docs/design/samplers.md §7 a); the model then
  // predicts the unknown ones from the exact conditional given the clean known
  // values it reads from x_t, and outputs 0 at known coordinates.
  GaussianModel(const Schedule& schedule, Eigen::VectorXd mu, Eigen::MatrixXd cov,
                PredictionType output = PredictionType::Epsilon,
                GaussianTime time = GaussianTime::Level, std::vector<bool> known = {});
  int dims() const { return int(mu_.size()); }

  template <typename S>
  void predict(const S* x_t, const Level& level, S* out, size_t numel) const;
  template <typename S>
  ModelFn<S> fn(size_t numel) const {
    return [this, numel](const S* x, const Level& l, S* o) { predict(x, l, o, numel); };
  }

 private:
  Level resolve(const Level& level) const;
  const Schedule& schedule_;
  Eigen::VectorXd mu_;
  Eigen::MatrixXd cov_;
  PredictionType output_;
  GaussianTime time_;
  std::vector<int> known_, unknown_;
  Eigen::MatrixXd cond_gain_;  // Σ_UK Σ_KK^{-1}
  Eigen::MatrixXd cond_cov_;   // Σ_U|K
  bool diagonal_;
};

struct GaussianLaw {
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
};

// Runs the pipeline under test on `batch` independent states stored in x
// (batch x dims, row-major), drawing all its normals from rng.
using GaussianPipeline = std::function<void(int batch, double* x, RandomSource* rng)>;

// Exact law of the pipeline's output when the start is N(start.mean, start.cov).
// Requires: the pipeline is affine (no clipping) and draws normals only in fills of
// exactly batch x dims values (the samplers and conditioning hooks do).
GaussianLaw exact_output_law(int dims, const GaussianLaw& start, const GaussianPipeline& pipeline);

// 1-D deterministic pipelines: out = k x_T + c (docs/design/samplers.md §9.2 affine trick).
struct AffineResponse {
  double k, c;
};
AffineResponse affine_response(const GaussianPipeline& pipeline);

// Closed forms for scalar data N(mu, s²) (docs/design/samplers.md §9.1).
double gaussian_marginal_var(const Level& level, double s);   // v = α² s² + σ²
double gaussian_posterior_var(const Level& level, double s);  // P = Var(x0 | x_t) = s² σ²/v
// Relative variance error of the "grid floor": exact ODE to `last`, then the x0 jump (§4.5).
double grid_floor_rel_var(const Level& last, double s);

// Hooks for one pipeline run together with the objects they refer to.
struct OwnedHooks {
  SamplerHooks<double> hooks;
  std::shared_ptr<void> owner;
};
using HookFactory = std::function<OwnedHooks(int batch, RandomSource* rng)>;

// Sampler + model (+ hooks made per run for the batch size and random source) as a
// pipeline. schedule and model are referenced and must outlive the pipeline.
GaussianPipeline sampler_pipeline(const Schedule& schedule, const SamplerConfig& config,
                                  const GaussianModel& model, HookFactory hooks = {});

}  // namespace caslayout::diffusion
