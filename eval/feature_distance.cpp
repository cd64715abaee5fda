#include "eval/feature_distance.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"

namespace caslayout::eval {

Eigen::MatrixXd to_matrix(const FeatureMatrix& rows) {
  CL_CHECK(!rows.empty(), "to_matrix: no rows");
  const size_t d = rows[0].size();
  Eigen::MatrixXd m(Eigen::Index(rows.size()), Eigen::Index(d));
  for (size_t i = 0; i < rows.size(); ++i) {
    CL_CHECK(rows[i].size() == d, "to_matrix: row ", i, " has ", rows[i].size(), " values, expected ", d);
    for (size_t j = 0; j < d; ++j) m(Eigen::Index(i), Eigen::Index(j)) = rows[i][j];
  }
  return m;
}

Eigen::MatrixXd Pca::project(const Eigen::MatrixXd& x) const {
  CL_CHECK(x.cols() == mean.size(), "Pca::project: ", x.cols(), " columns, fitted on ", mean.size());
  return (x.rowwise() - mean) * components;
}

Pca fit_pca(const Eigen::MatrixXd& x, int k) {
  CL_CHECK(x.rows() >= 2, "fit_pca needs two samples, got ", x.rows());
  Pca p;
  p.mean = x.colwise().mean();
  Eigen::MatrixXd c = x.rowwise() - p.mean;
  k = int(std::min<Eigen::Index>({Eigen::Index(k), x.rows() - 1, x.cols()}));
  // Thin SVD of the centred data: its right singular vectors are the principal
  // axes, and it never forms the D x D covariance.
  Eigen::BDCSVD<Eigen::MatrixXd> svd(c, Eigen::ComputeThinV);
  p.components = svd.matrixV().leftCols(k);
  return p;
}

namespace {
Eigen::MatrixXd covariance(const Eigen::MatrixXd& x, Eigen::RowVectorXd* mean) {
  *mean = x.colwise().mean();
  Eigen::MatrixXd c = x.rowwise() - *mean;
  return (c.transpose() * c) / double(x.rows() - 1);
}
}  // namespace

double frechet_distance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  CL_CHECK(a.rows() >= 2 && b.rows() >= 2, "frechet_distance needs two samples per set, got ", a.rows(), " and ",
           b.rows());
  CL_CHECK(a.cols() == b.cols(), "frechet_distance: widths ", a.cols(), " and ", b.cols());
  Eigen::RowVectorXd ma, mb;
  Eigen::MatrixXd sa = covariance(a, &ma), sb = covariance(b, &mb);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ea(sa);
  Eigen::VectorXd la = ea.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  Eigen::MatrixXd root_a = ea.eigenvectors() * la.asDiagonal() * ea.eigenvectors().transpose();
  Eigen::MatrixXd m = root_a * sb * root_a;
  m = 0.5 * (m + m.transpose());  // symmetric up to rounding; make it exactly so
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> em(m, Eigen::EigenvaluesOnly);
  double tr_root = em.eigenvalues().cwiseMax(0.0).cwiseSqrt().sum();
  double fd = (ma - mb).squaredNorm() + sa.trace() + sb.trace() - 2 * tr_root;
  // Rounding can leave a tiny negative value for identical sets.
  return std::max(0.0, fd);
}

namespace {
std::vector<Eigen::Index> choose(Eigen::Index n, int m, Rng& rng) {
  // Partial Fisher-Yates: m distinct indices.
  std::vector<Eigen::Index> idx(static_cast<size_t>(n));
  std::iota(idx.begin(), idx.end(), Eigen::Index(0));
  for (int i = 0; i < m; ++i) std::swap(idx[size_t(i)], idx[size_t(i + rng.randint(n - i))]);
  idx.resize(size_t(m));
  return idx;
}
}  // namespace

KidResult kernel_distance(const Eigen::MatrixXd& real, const Eigen::MatrixXd& gen, int subsets, int max_subset,
                          Rng& rng) {
  CL_CHECK(real.cols() == gen.cols(), "kernel_distance: widths ", real.cols(), " and ", gen.cols());
  const int m = int(std::min<Eigen::Index>({real.rows(), gen.rows(), Eigen::Index(max_subset)}));
  CL_CHECK(m >= 2, "kernel_distance needs two samples per set, got subset size ", m);
  CL_CHECK(subsets >= 1, "kernel_distance: ", subsets, " subsets");
  const double d = double(real.cols());
  KidResult r;
  r.subset_size = m;
  r.subsets = subsets;
  std::vector<double> per(static_cast<size_t>(subsets));
  for (int s = 0; s < subsets; ++s) {
    auto ix = choose(gen.rows(), m, rng);
    auto iy = choose(real.rows(), m, rng);
    Eigen::MatrixXd x(m, gen.cols()), y(m, real.cols());
    for (int i = 0; i < m; ++i) x.row(i) = gen.row(ix[size_t(i)]), y.row(i) = real.row(iy[size_t(i)]);
    auto kern = [&](const Eigen::MatrixXd& p, const Eigen::MatrixXd& q) {
      return ((p * q.transpose()).array() / d + 1.0).cube().matrix().eval();
    };
    Eigen::MatrixXd a = kern(x, x) + kern(y, y);
    Eigen::MatrixXd b = kern(x, y);
    per[size_t(s)] = (a.sum() - a.diagonal().sum()) / (m - 1) - b.sum() * 2 / m;
  }
  double t = std::accumulate(per.begin(), per.end(), 0.0);
  r.kid = t / subsets / m;
  double mean = r.kid, var = 0;
  for (double v : per) var += (v / m - mean) * (v / m - mean);
  r.subset_std = subsets > 1 ? std::sqrt(var / (subsets - 1)) : 0.0;
  return r;
}

}  // namespace caslayout::eval
