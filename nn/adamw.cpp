#include "nn/adamw.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/parallel.h"

namespace caslayout::nn {

namespace {

using Arr = Eigen::Map<Eigen::ArrayXf>;
using CArr = Eigen::Map<const Eigen::ArrayXf>;
// Elements per inner block: p, g, m, v of one block (4 × 8 KiB) stay in L1
// between the three passes, so DRAM sees each array once per step.
constexpr int64_t kBlock = 2048;

struct Coeffs {
  float b1, one_minus_b1, b2, one_minus_b2, step_size, inv_sqrt_bc2, eps, decay;
};

void validate(const AdamWConfig& c) {
  CL_CHECK(c.lr >= 0 && c.beta1 >= 0 && c.beta1 < 1 && c.beta2 >= 0 && c.beta2 < 1 && c.eps > 0 &&
               c.weight_decay >= 0,
           "AdamW: invalid config lr ", c.lr, ", betas (", c.beta1, ", ", c.beta2, "), eps ", c.eps,
           ", weight_decay ", c.weight_decay);
}

// [lo, hi) of the flat buffers with one set of coefficients.
// decay: the weight-decay factor 1 − lr·wd, or 1 outside the decay segment.
void update_range(float* p, const float* g, float* m, float* v, int64_t lo, int64_t hi, const Coeffs& k,
                  float decay) {
  for (int64_t b = lo; b < hi; b += kBlock) {
    const int64_t n = std::min(kBlock, hi - b);
    Arr pm(p + b, n), mm(m + b, n), vm(v + b, n);
    CArr gm(g + b, n);
    mm = k.b1 * mm + k.one_minus_b1 * gm;
    vm = k.b2 * vm + k.one_minus_b2 * gm.square();
    pm = pm * decay - k.step_size * mm / (vm.sqrt() * k.inv_sqrt_bc2 + k.eps);
  }
}

}  // namespace

AdamW::AdamW(ParamBuffer& params, const AdamWConfig& cfg)
    : params_(params), cfg_(cfg), m_(Tensor::zeros(Shape{params.numel()})), v_(Tensor::zeros(Shape{params.numel()})) {
  validate(cfg_);
}

void AdamW::set_config(const AdamWConfig& cfg) {
  validate(cfg);
  cfg_ = cfg;
}

void AdamW::step() { step(cfg_.lr); }

void AdamW::step(double lr) {
  CL_CHECK(lr >= 0 && std::isfinite(lr), "AdamW: learning rate ", lr);
  params_.check_bound();
  ++step_;
  const double t = static_cast<double>(step_);
  const double bc1 = 1.0 - std::pow(cfg_.beta1, t), bc2 = 1.0 - std::pow(cfg_.beta2, t);
  const Coeffs k{static_cast<float>(cfg_.beta1),
                 static_cast<float>(1.0 - cfg_.beta1),
                 static_cast<float>(cfg_.beta2),
                 static_cast<float>(1.0 - cfg_.beta2),
                 static_cast<float>(lr / bc1),
                 static_cast<float>(1.0 / std::sqrt(bc2)),
                 static_cast<float>(cfg_.eps),
                 static_cast<float>(1.0 - lr * cfg_.weight_decay)};
  float* p = params_.values().data();
  const float* g = params_.grads().data();
  float* m = m_.data();
  float* v = v_.data();
  const int64_t n = params_.numel(), nd = params_.decay_numel();
  // Chunks of whole blocks; the decay boundary splits at most one chunk. Below
  // 64 blocks (~130k parameters, ~30 µs) a fork/join costs more than it saves.
  const int64_t blocks = (n + kBlock - 1) / kBlock;
  parallel_for(blocks, 64, [&](int64_t b, int64_t e) {
    const int64_t lo = b * kBlock, hi = std::min(n, e * kBlock);
    const int64_t mid = std::clamp(nd, lo, hi);
    if (lo < mid) update_range(p, g, m, v, lo, mid, k, k.decay);
    if (mid < hi) update_range(p, g, m, v, mid, hi, k, 1.f);
  });
}

void AdamW::save_state(CheckpointWriter& w, const std::string& prefix) const {
  for (const auto& s : params_.segments()) {
    w.add(join_name(prefix, "m." + s.name), m_.rows(s.offset, s.offset + s.numel).view(s.param.shape()));
    w.add(join_name(prefix, "v." + s.name), v_.rows(s.offset, s.offset + s.numel).view(s.param.shape()));
  }
  w.meta()[prefix] = {{"step", static_cast<uint64_t>(step_)},
                      {"config",
                       {{"lr", cfg_.lr},
                        {"beta1", cfg_.beta1},
                        {"beta2", cfg_.beta2},
                        {"eps", cfg_.eps},
                        {"weight_decay", cfg_.weight_decay}}}};
}

void AdamW::load_state(const CheckpointReader& r, const std::string& prefix) {
  std::vector<ExpectedTensor> want;
  for (const auto& s : params_.segments()) {
    want.push_back({join_name(prefix, "m." + s.name), s.param.shape()});
    want.push_back({join_name(prefix, "v." + s.name), s.param.shape()});
  }
  r.check_matches(want, prefix + ".");
  const auto& meta = r.meta();
  if (!meta.contains(prefix) || !meta[prefix].is_object() || !meta[prefix].contains("step") ||
      !meta[prefix]["step"].is_number_unsigned())
    throw InputError(SourceLoc{r.path(), 0, 0, "/meta/" + prefix + "/step"},
                     "optimizer state lacks its step count (expected an unsigned integer)");
  const int64_t step = meta[prefix]["step"].get<int64_t>();
  for (const auto& s : params_.segments()) {
    Tensor mv = m_.rows(s.offset, s.offset + s.numel).view(s.param.shape());
    Tensor vv = v_.rows(s.offset, s.offset + s.numel).view(s.param.shape());
    r.read_into(join_name(prefix, "m." + s.name), mv);
    r.read_into(join_name(prefix, "v." + s.name), vv);
  }
  step_ = step;
}

}  // namespace caslayout::nn
