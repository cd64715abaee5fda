#include "diffusion/gaussian_testbed.h"

#include <cmath>

#include "core/error.h"

namespace caslayout::diffusion {

GaussianModel::GaussianModel(const Schedule& schedule, Eigen::VectorXd mu, Eigen::MatrixXd cov,
                             PredictionType output, GaussianTime time, std::vector<bool> known)
    : schedule_(schedule), mu_(std::move(mu)), cov_(std::move(cov)), output_(output), time_(time) {
  const int d = int(mu_.size());
  CL_CHECK(d > 0 && cov_.rows() == d && cov_.cols() == d, "Gaussian model: mean ", d, ", cov ",
           cov_.rows(), "x", cov_.cols());
  if (known.empty()) known.assign(d, false);
  CL_CHECK(int(known.size()) == d, "known mask of ", known.size(), " for ", d, " dims");
  for (int i = 0; i < d; ++i) (known[i] ? known_ : unknown_).push_back(i);
  CL_CHECK(!unknown_.empty(), "every coordinate is known");
  const int nu = int(unknown_.size()), nk = int(known_.size());
  Eigen::MatrixXd suu(nu, nu), suk(nu, nk), skk(nk, nk);
  for (int a = 0; a < nu; ++a) {
    for (int b = 0; b < nu; ++b) suu(a, b) = cov_(unknown_[a], unknown_[b]);
    for (int b = 0; b < nk; ++b) suk(a, b) = cov_(unknown_[a], known_[b]);
  }
  for (int a = 0; a < nk; ++a)
    for (int b = 0; b < nk; ++b) skk(a, b) = cov_(known_[a], known_[b]);
  if (nk > 0) {
    cond_gain_ = suk * skk.inverse();
    cond_cov_ = suu - cond_gain_ * suk.transpose();
  } else {
    cond_gain_ = Eigen::MatrixXd::Zero(nu, 0);
    cond_cov_ = suu;
  }
  diagonal_ = cond_cov_.isDiagonal(0.0);
}

Level GaussianModel::resolve(const Level& level) const {
  if (time_ == GaussianTime::Level) return level;
  return schedule_.level(int(std::nearbyint(level.timestep)));
}

template <typename S>
void GaussianModel::predict(const S* x_t, const Level& lv, S* out, size_t numel) const {
  const int d = dims();
  CL_CHECK(numel % d == 0, "state of ", numel, " values is not a multiple of ", d, " dims");
  const Level level = resolve(lv);
  const double a = level.alpha, s = level.sigma;
  const int nu = int(unknown_.size()), nk = int(known_.size());
  const size_t batch = numel / d;
  // ε_U = σ (α² C + σ² I)^{-1} (x_U - α μ_c),  x0_U = μ_c + α C (α² C + σ² I)^{-1} (x_U - α μ_c),
  // with μ_c = μ_U + G (x_K - μ_K). Gains once per call, then plain loops per sample.
  const Eigen::MatrixXd inv =
      (a * a * cond_cov_ + s * s * Eigen::MatrixXd::Identity(nu, nu)).inverse();
  const Eigen::MatrixXd eps_gain = s * inv;
  const Eigen::MatrixXd x0_gain = a * cond_cov_ * inv;
  // Output = wx * r + wm * μ_c per unknown row: ε (wm = 0), x0 or v = α ε - σ x0.
  Eigen::MatrixXd wx(nu, nu);
  double wm = 0;
  switch (output_) {
    case PredictionType::Epsilon:
      wx = eps_gain;
      break;
    case PredictionType::X0:
      wx = x0_gain, wm = 1;
      break;
    case PredictionType::V:
      wx = a * eps_gain - s * x0_gain, wm = -s;
      break;
  }
  if (diagonal_) wx = Eigen::MatrixXd(wx.diagonal().asDiagonal());
  // Row-major flat copies: the loops below run once per sample and level.
  std::vector<double> w(size_t(nu) * nu), g(size_t(nu) * nk), mu_c(nu), r(nu), xk(nk);
  for (int j = 0; j < nu; ++j) {
    for (int k = 0; k < nu; ++k) w[j * nu + k] = wx(j, k);
    for (int k = 0; k < nk; ++k) g[j * nk + k] = cond_gain_(j, k);
  }
  const int* ui = unknown_.data();
  const int* ki = known_.data();
  const double* mu = mu_.data();
  for (size_t b = 0; b < batch; ++b) {
    const S* xb = x_t + b * d;
    S* ob = out + b * d;
    for (int k = 0; k < nk; ++k) xk[k] = double(xb[ki[k]]) - mu[ki[k]];
    for (int j = 0; j < nu; ++j) {
      double m = mu[ui[j]];
      for (int k = 0; k < nk; ++k) m += g[j * nk + k] * xk[k];
      mu_c[j] = m;
      r[j] = double(xb[ui[j]]) - a * m;
    }
    for (int k = 0; k < nk; ++k) ob[ki[k]] = S(0);
    for (int j = 0; j < nu; ++j) {
      double v = wm * mu_c[j];
      for (int k = 0; k < nu; ++k) v += w[j * nu + k] * r[k];
      ob[ui[j]] = S(v);
    }
  }
}

template void GaussianModel::predict<float>(const float*, const Level&, float*, size_t) const;
template void GaussianModel::predict<double>(const double*, const Level&, double*, size_t) const;

namespace {

// Zeros, counting how many values each call asked for.
class CountingSource final : public RandomSource {
 public:
  void fill_normal(double* out, size_t n) override { fill(out, n); }
  void fill_normal(float* out, size_t n) override { fill(out, n); }
  uint64_t uniform_index(uint64_t) override { return 0; }
  std::vector<size_t> calls;

 private:
  template <typename T>
  void fill(T* out, size_t n) {
    calls.push_back(n);
    for (size_t i = 0; i < n; ++i) out[i] = 0;
  }
};

// Fill f gives probe (first + f*dims + d) a 1 in its coordinate d, every other value 0.
class BasisSource final : public RandomSource {
 public:
  BasisSource(int dims, int batch, int first) : dims_(dims), batch_(batch), first_(first) {}
  void fill_normal(double* out, size_t n) override { fill(out, n); }
  void fill_normal(float* out, size_t n) override { fill(out, n); }
  uint64_t uniform_index(uint64_t) override { return 0; }

 private:
  template <typename T>
  void fill(T* out, size_t n) {
    CL_CHECK(n == size_t(batch_) * dims_, "exact_output_law: a fill of ", n,
             " values, expected batch x dims = ", size_t(batch_) * dims_);
    for (size_t i = 0; i < n; ++i) out[i] = 0;
    for (int d = 0; d < dims_; ++d) {
      const int probe = first_ + call_ * dims_ + d;
      CL_CHECK(probe < batch_, "exact_output_law: more draws than in the counting pass");
      out[size_t(probe) * dims_ + d] = 1;
    }
    ++call_;
  }
  int dims_, batch_, first_, call_ = 0;
};

}  // namespace

GaussianLaw exact_output_law(int dims, const GaussianLaw& start, const GaussianPipeline& pipeline) {
  CL_CHECK(start.mean.size() == dims && start.cov.rows() == dims, "start law of the wrong size");
  // Pass 1: how many normal fills does one run make?
  CountingSource counter;
  std::vector<double> x1(start.mean.data(), start.mean.data() + dims);
  pipeline(1, x1.data(), &counter);
  for (size_t n : counter.calls)
    CL_CHECK(n == size_t(dims), "exact_output_law: a fill of ", n, " values per sample");
  const int fills = int(counter.calls.size());
  // Pass 2: the probes.
  const int first_noise = 1 + dims;
  const int batch = first_noise + fills * dims;
  std::vector<double> x(size_t(batch) * dims);
  for (int b = 0; b < batch; ++b)
    for (int d = 0; d < dims; ++d)
      x[size_t(b) * dims + d] = start.mean[d] + (b == 1 + d ? 1.0 : 0.0);
  BasisSource basis(dims, batch, first_noise);
  pipeline(batch, x.data(), &basis);
  Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> out(
      x.data(), batch, dims);
  GaussianLaw law;
  law.mean = out.row(0).transpose();
  Eigen::MatrixXd A(dims, dims);
  for (int d = 0; d < dims; ++d) A.col(d) = out.row(1 + d).transpose() - law.mean;
  law.cov = A * start.cov * A.transpose();
  for (int p = first_noise; p < batch; ++p) {
    const Eigen::VectorXd g = out.row(p).transpose() - law.mean;
    law.cov.noalias() += g * g.transpose();
  }
  return law;
}

AffineResponse affine_response(const GaussianPipeline& pipeline) {
  std::vector<double> x = {0.0, 1.0};
  pipeline(2, x.data(), nullptr);
  return {x[1] - x[0], x[0]};
}

double gaussian_marginal_var(const Level& l, double s) {
  return l.alpha * l.alpha * s * s + l.sigma * l.sigma;
}

double gaussian_posterior_var(const Level& l, double s) {
  return s * s * l.sigma * l.sigma / gaussian_marginal_var(l, s);
}

double grid_floor_rel_var(const Level& last, double s) {
  return -last.sigma * last.sigma / gaussian_marginal_var(last, s);
}

GaussianPipeline sampler_pipeline(const Schedule& schedule, const SamplerConfig& config,
                                  const GaussianModel& model, HookFactory hooks) {
  return [&schedule, config, &model, hooks](int batch, double* x, RandomSource* rng) {
    const size_t numel = size_t(batch) * model.dims();
    Sampler<double> sampler(schedule, config, numel);
    const OwnedHooks h = hooks ? hooks(batch, rng) : OwnedHooks{};
    sampler.run(x, model.fn<double>(numel), rng, h.hooks);
  };
}

}  // namespace caslayout::diffusion
