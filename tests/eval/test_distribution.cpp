#include <catch2/catch.hpp>
#include <cmath>

#include "core/error.h"

#include "core/rng.h"
#include "data/vocab.h"
#include "eval/feature_distance.h"
#include "eval/metric_category.h"
#include "eval/occupancy_features.h"
#include "eval/sca.h"
#include "eval_rooms.h"

using namespace caslayout;
using namespace caslayout::eval;
using namespace caslayout::eval::testing;

namespace {
Eigen::MatrixXd gaussian(int n, int d, double shift, uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXd m(n, d);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j) m(i, j) = rng.normal_double() * (1.0 + 0.3 * j) + shift;
  return m;
}
}  // namespace

TEST_CASE("TKL of a set against itself is 0, and KL(p||q) otherwise", "[eval][tkl]") {
  const auto& v = data::builtin_vocab("bedroom");
  std::vector<data::Room> a = {room("a", rect(-2, -2, 2, 2), {obj("double_bed", box(0, 0, 1, 1)), obj("nightstand", box(1.5, 1.5, 0.2, 0.2))}),
                               room("b", rect(-2, -2, 2, 2), {obj("wardrobe", box(0, 0, 1, 0.3))})};
  auto p = class_distribution(a, v);
  CHECK(category_kl(p, p) == 0.0);
  std::vector<data::Room> g = {room("g", rect(-2, -2, 2, 2), {obj("double_bed", box(0, 0, 1, 1)), obj("double_bed", box(0, 0, 1, 1))})};
  auto q = class_distribution(g, v);
  // p = 1/3 each for bed, nightstand, wardrobe; q = all beds.
  double expect = (1.0 / 3) * (std::log(1.0 / 3 + 1e-6) - std::log(1 + 1e-6)) +
                  2 * (1.0 / 3) * (std::log(1.0 / 3 + 1e-6) - std::log(1e-6));
  CHECK(category_kl(p, q) == Approx(expect).epsilon(1e-12));
  CHECK_THROWS_AS(class_counts(room("x", rect(-1, -1, 1, 1), {obj("sofa_bed", box(0, 0, 1, 1))}), v), InputError);
}

TEST_CASE("count KL sees two beds per room where TKL does not", "[eval][tkl]") {
  const auto& v = data::builtin_vocab("bedroom");
  const int bed = v.class_index("double_bed"), ns = v.class_index("nightstand");
  auto bed_room = [](const std::string& uid, int beds, int stands) {
    std::vector<data::Object> o;
    for (int k = 0; k < beds; ++k) o.push_back(obj("double_bed", box(0, 0, 1, 1)));
    for (int k = 0; k < stands; ++k) o.push_back(obj("nightstand", box(1.5, 1.5, 0.2, 0.2)));
    return room(uid, rect(-2, -2, 2, 2), o);
  };
  // Real: every room one bed and one nightstand. Generated: the same objects pooled
  // (TKL 0), but half the rooms have two beds and the other half two nightstands.
  const std::vector<data::Room> real = {bed_room("a", 1, 1), bed_room("b", 1, 1)};
  const std::vector<data::Room> gen = {bed_room("g", 2, 0), bed_room("h", 0, 2)};
  const auto p = class_distribution(real, v);
  CHECK(category_kl(p, class_distribution(gen, v)) == Approx(0.0).margin(1e-12));
  const CountHistogram hp = count_histograms(real, v), hq = count_histograms(gen, v);
  CHECK(hp[size_t(bed)][1] == 1.0);
  CHECK(hq[size_t(bed)][0] == 0.5);
  CHECK(hq[size_t(bed)][2] == 0.5);
  CHECK(count_kl(hp, hp, p) == 0.0);
  // Each of the two classes: real all in bin 1, generated none there: ln(1 + 1e-6) - ln(1e-6), weight 1/2.
  const double per_class = std::log(1 + 1e-6) - std::log(1e-6);
  CHECK(count_kl(hp, hq, p) == Approx(per_class).epsilon(1e-9));
  CHECK(hq[size_t(ns)][3] == 0.0);
  // Four or more of a class land in the last bin.
  CHECK(count_histograms({bed_room("x", 5, 0)}, v)[size_t(bed)][3] == 1.0);
}

TEST_CASE("FD of a set against itself is 0; a mean shift adds its squared norm", "[eval][fd]") {
  Eigen::MatrixXd x = gaussian(300, 6, 0.0, 7);
  CHECK(frechet_distance(x, x) == Approx(0.0).margin(1e-9));
  Eigen::MatrixXd y = x;
  y.col(2).array() += 2.0;  // same covariance, mean moved by 2 along one axis
  CHECK(frechet_distance(x, y) == Approx(4.0).epsilon(1e-8));
  // A different spread: FD = Tr((sqrt Σa − sqrt Σb)²) for commuting covariances.
  Eigen::MatrixXd z = 2.0 * x;
  Eigen::RowVectorXd mu = x.colwise().mean();
  Eigen::MatrixXd c = x.rowwise() - mu;
  Eigen::MatrixXd cov = c.transpose() * c / double(x.rows() - 1);
  CHECK(frechet_distance(x, z) == Approx(mu.squaredNorm() + cov.trace()).epsilon(1e-8));
}

TEST_CASE("PCA keeps the largest-variance axes and is capped by the sample count", "[eval][fd]") {
  Eigen::MatrixXd x = gaussian(200, 5, 1.0, 3);
  Pca p = fit_pca(x, 3);
  REQUIRE(p.components.cols() == 3);
  Eigen::MatrixXd gram = p.components.transpose() * p.components;
  CHECK((gram - Eigen::MatrixXd::Identity(3, 3)).norm() < 1e-10);
  // Column j has standard deviation 1 + 0.3 j: the first axis is mostly column 4.
  CHECK(std::fabs(p.components(4, 0)) > 0.9);
  CHECK(fit_pca(x.topRows(4), 64).components.cols() == 3);
}

TEST_CASE("KID follows clean-fid's estimator", "[eval][kid]") {
  Eigen::MatrixXd x = gaussian(12, 4, 0.0, 1), y = gaussian(12, 4, 0.5, 2);
  // With m = n every subset is the whole set, so one draw equals the formula.
  Rng rng(5);
  KidResult k = kernel_distance(x, y, 3, 1000, rng);
  const double d = 4, m = 12;
  auto kern = [&](const Eigen::MatrixXd& p, const Eigen::MatrixXd& q) {
    Eigen::MatrixXd r(p.rows(), q.rows());
    for (int i = 0; i < p.rows(); ++i)
      for (int j = 0; j < q.rows(); ++j) r(i, j) = std::pow(p.row(i).dot(q.row(j)) / d + 1, 3);
    return r;
  };
  Eigen::MatrixXd a = kern(y, y) + kern(x, x), b = kern(y, x);
  double t = (a.sum() - a.diagonal().sum()) / (m - 1) - b.sum() * 2 / m;
  CHECK(k.subset_size == 12);
  CHECK(k.kid == Approx(t / m).epsilon(1e-10));
  // Far apart sets score much higher than two draws of one distribution.
  Rng r2(5);
  double same = kernel_distance(gaussian(200, 4, 0, 11), gaussian(200, 4, 0, 12), 20, 100, r2).kid;
  double far = kernel_distance(gaussian(200, 4, 0, 11), gaussian(200, 4, 2, 12), 20, 100, r2).kid;
  CHECK(far > 10 * std::fabs(same));
}

TEST_CASE("occupancy features: per-class cell fractions then counts", "[eval][features]") {
  const auto& v = data::builtin_vocab("bedroom");
  // The bedroom raster spans ±3.1 m in 8 cells of 0.775 m; a box exactly over
  // cell (row 0, col 0) fills it.
  double c = -3.1 + 0.775 / 2;
  auto r = room("r", rect(-3, -3, 3, 3), {obj("wardrobe", box(c, c, 0.775 / 2, 0.775 / 2, 1.0)),
                                          obj("nightstand", box(c, c, 0.775 / 4, 0.775 / 4, 0.2))});
  auto f = occupancy_features(r, v);
  REQUIRE(int(f.size()) == occupancy_dims(v));
  CHECK(f.size() == size_t(21 * 65));
  int w = v.class_index("wardrobe"), n = v.class_index("nightstand");
  // The taller wardrobe is painted last and covers the nightstand.
  CHECK(f[size_t(w) * 64] == Approx(1.0));
  CHECK(f[size_t(n) * 64] == 0.0);
  CHECK(f[size_t(21) * 64 + w] == 1.0);
  CHECK(f[size_t(21) * 64 + n] == 1.0);
  double total = 0;
  for (int k = 0; k < 21 * 64; ++k) total += f[size_t(k)];
  CHECK(total == Approx(1.0));
}

TEST_CASE("SCA tells separable sets apart and not identical ones", "[eval][sca]") {
  auto rows = [](const Eigen::MatrixXd& m) {
    FeatureMatrix f(size_t(m.rows()));
    for (int i = 0; i < m.rows(); ++i) f[size_t(i)] = std::vector<double>(m.row(i).data(), m.row(i).data() + m.cols());
    return f;
  };
  ScaOptions opt;
  opt.seeds = 2;
  opt.epochs = 10;
  // Row-major copies so row(i).data() is contiguous.
  using RM = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  RM real = gaussian(160, 8, 0.0, 21), fake = gaussian(160, 8, 1.5, 22), same = gaussian(160, 8, 0.0, 23);
  auto sep = scene_classification_accuracy(rows(real), rows(fake), opt);
  CHECK(sep.per_seed.size() == 2);
  CHECK(sep.curves[0].size() == 2);
  CHECK(sep.train_per_class == 80);
  CHECK(sep.mean > 0.85);
  auto id = scene_classification_accuracy(rows(real), rows(same), opt);
  CHECK(id.mean > 0.3);
  CHECK(id.mean < 0.7);
  CHECK_THROWS_AS(scene_classification_accuracy(rows(real.topRows(1)), rows(fake), opt), InputError);
}
