#include "eval/sca.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "core/index_tensor.h"
#include "core/parallel.h"
#include "core/ops/loss.h"
#include "core/rng.h"
#include "core/var.h"
#include "nn/adamw.h"
#include "nn/mlp.h"
#include "nn/param_buffer.h"

namespace caslayout::eval {

namespace {
struct Split {
  std::vector<const std::vector<double>*> x;
  std::vector<int32_t> y;  // 1 = real, 0 = generated
};

Split make_split(const FeatureMatrix& real, const FeatureMatrix& gen, bool second_half) {
  auto half = [&](const FeatureMatrix& m) {
    size_t h = m.size() / 2;
    return second_half ? std::make_pair(h, m.size()) : std::make_pair(size_t(0), h);
  };
  auto [rb, re] = half(real);
  auto [gb, ge] = half(gen);
  size_t n = std::min(re - rb, ge - gb);
  Split s;
  for (size_t i = 0; i < n; ++i) s.x.push_back(&real[rb + i]), s.y.push_back(1);
  for (size_t i = 0; i < n; ++i) s.x.push_back(&gen[gb + i]), s.y.push_back(0);
  return s;
}

// Rows `idx` of the split, standardised, as a (rows, D) tensor.
Tensor batch_tensor(const Split& s, const std::vector<size_t>& idx, const std::vector<double>& mean,
                    const std::vector<double>& inv_std) {
  const size_t d = mean.size();
  Tensor t({int64_t(idx.size()), int64_t(d)});
  float* p = t.data();
  for (size_t r = 0; r < idx.size(); ++r) {
    const auto& row = *s.x[idx[r]];
    for (size_t j = 0; j < d; ++j) p[r * d + j] = float((row[j] - mean[j]) * inv_std[j]);
  }
  return t;
}

// The classifier's GEMMs are tiny: forking threads for them costs more than it
// saves (4x slower on a busy 2-core machine), so training runs on one thread.
class SingleThread {
 public:
  SingleThread() : prev_(num_threads()) { set_num_threads(1); }
  ~SingleThread() { set_num_threads(prev_); }
  SingleThread(const SingleThread&) = delete;
  SingleThread& operator=(const SingleThread&) = delete;

 private:
  int prev_;
};

double accuracy(const nn::Mlp& model, const Split& s, const std::vector<double>& mean,
                const std::vector<double>& inv_std) {
  NoGradGuard ng;
  std::vector<size_t> all(s.x.size());
  std::iota(all.begin(), all.end(), 0);
  Var logits = model.forward(Var(batch_tensor(s, all, mean, inv_std)));
  const float* l = logits.value().data();
  long correct = 0;
  for (size_t r = 0; r < all.size(); ++r) correct += int32_t(l[2 * r + 1] > l[2 * r]) == s.y[r];
  return double(correct) / double(all.size());
}
}  // namespace

ScaResult scene_classification_accuracy(const FeatureMatrix& real, const FeatureMatrix& gen, const ScaOptions& opt,
                                        const std::function<void(int, double)>& progress) {
  if (real.size() < 2 || gen.size() < 2)
    throw InputError(detail::cat("SCA needs at least 2 real and 2 generated rooms (a train and a test half), got ",
                                 real.size(), " and ", gen.size()));
  CL_CHECK(opt.seeds >= 1 && opt.epochs >= 1 && opt.eval_every >= 1 && opt.batch >= 1, "bad ScaOptions");
  Split train = make_split(real, gen, false), test = make_split(real, gen, true);
  CL_CHECK(!train.x.empty() && !test.x.empty(), "SCA: empty split");
  const size_t d = train.x[0]->size();

  std::vector<double> mean(d, 0.0), inv_std(d, 1.0);
  for (const auto* row : train.x)
    for (size_t j = 0; j < d; ++j) mean[j] += (*row)[j];
  for (auto& m : mean) m /= double(train.x.size());
  for (size_t j = 0; j < d; ++j) {
    double v = 0;
    for (const auto* row : train.x) v += ((*row)[j] - mean[j]) * ((*row)[j] - mean[j]);
    double sd = std::sqrt(v / double(train.x.size()));
    // Constant features (a class never seen in a cell) stay at 0 after centring.
    inv_std[j] = sd > 1e-9 ? 1.0 / sd : 1.0;
  }

  SingleThread one_thread;
  ScaResult res;
  res.train_per_class = long(train.x.size() / 2);
  res.test_per_class = long(test.x.size() / 2);
  for (int s = 0; s < opt.seeds; ++s) {
    Rng rng(opt.first_seed + uint64_t(s));
    nn::Mlp model({int64_t(d), opt.hidden, 2}, nn::Activation::Relu, rng);
    nn::ParamBuffer params(model.named_parameters(), nn::decay_matrices_only);
    nn::AdamWConfig cfg;
    cfg.lr = opt.lr;
    cfg.weight_decay = opt.weight_decay;
    nn::AdamW adam(params, cfg);
    std::vector<size_t> order(train.x.size());
    std::iota(order.begin(), order.end(), 0);
    std::vector<double> curve;
    for (int epoch = 1; epoch <= opt.epochs; ++epoch) {
      model.train();
      for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[size_t(rng.randint(int64_t(i)))]);
      for (size_t b = 0; b < order.size(); b += size_t(opt.batch)) {
        std::vector<size_t> idx(order.begin() + long(b), order.begin() + long(std::min(order.size(), b + opt.batch)));
        std::vector<int32_t> y(idx.size());
        for (size_t k = 0; k < idx.size(); ++k) y[k] = train.y[idx[k]];
        params.zero_grad();
        Var loss = cross_entropy(model.forward(Var(batch_tensor(train, idx, mean, inv_std))),
                                 IndexTensor(Shape{int64_t(y.size())}, y));
        loss.backward();
        adam.step();
      }
      if (epoch % opt.eval_every == 0 || epoch == opt.epochs) {
        model.eval();
        curve.push_back(accuracy(model, test, mean, inv_std));
      }
    }
    res.per_seed.push_back(curve.back());
    res.curves.push_back(std::move(curve));
    if (progress) progress(s + 1, res.per_seed.back());
  }
  res.mean = std::accumulate(res.per_seed.begin(), res.per_seed.end(), 0.0) / double(res.per_seed.size());
  double v = 0;
  for (double a : res.per_seed) v += (a - res.mean) * (a - res.mean);
  res.std = res.per_seed.size() > 1 ? std::sqrt(v / double(res.per_seed.size() - 1)) : 0.0;
  return res;
}

}  // namespace caslayout::eval
