#include "nn/ema.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "core/error.h"
#include "core/parallel.h"

namespace caslayout::nn {

namespace {
constexpr int64_t kBlock = 4096;  // with a grain of 32 blocks: serial below ~130k parameters
}

Ema::Ema(ParamBuffer& params, const EmaConfig& cfg) : params_(params), cfg_(cfg), shadow_(params.values().clone()) {
  CL_CHECK(cfg.max_decay >= 0 && cfg.max_decay < 1 && cfg.power > 0, "Ema: invalid config max_decay ",
           cfg.max_decay, ", power ", cfg.power);
}

double Ema::decay(int64_t k) const {
  return std::min(cfg_.max_decay, 1.0 - std::pow(1.0 + static_cast<double>(k), -cfg_.power));
}

void Ema::update() {
  const double d = decay(updates_);
  const float keep = static_cast<float>(d), take = static_cast<float>(1.0 - d);
  float* s = shadow_.data();
  const float* p = params_.values().data();
  const int64_t n = shadow_.numel(), blocks = (n + kBlock - 1) / kBlock;
  parallel_for(blocks, 32, [&](int64_t b, int64_t e) {
    const int64_t lo = b * kBlock, hi = std::min(n, e * kBlock);
    Eigen::Map<Eigen::ArrayXf> sm(s + lo, hi - lo);
    // keep·s + take·p (not s + take·(p − s)): decay_0 = 0 copies p exactly.
    sm = keep * sm + take * Eigen::Map<const Eigen::ArrayXf>(p + lo, hi - lo);
  });
  ++updates_;
}

void Ema::swap() {
  float* s = shadow_.data();
  float* p = params_.values().data();
  const int64_t n = shadow_.numel(), blocks = (n + kBlock - 1) / kBlock;
  parallel_for(blocks, 32, [&](int64_t b, int64_t e) {
    const int64_t lo = b * kBlock, hi = std::min(n, e * kBlock);
    std::swap_ranges(s + lo, s + hi, p + lo);
  });
}

void Ema::copy_to(Module& m) const {
  std::unordered_map<std::string, Var> target;
  for (auto& [name, v] : m.named_parameters()) target.emplace(name, v);
  for (const auto& seg : params_.segments()) {
    auto it = target.find(seg.name);
    CL_CHECK(it != target.end(), "Ema::copy_to: the target module has no parameter '", seg.name, "'");
    CL_CHECK(it->second.shape() == seg.param.shape(), "Ema::copy_to: '", seg.name, "' is ",
             it->second.shape().str(), " in the target, ", seg.param.shape().str(), " here");
    it->second.value().copy_from(shadow_.rows(seg.offset, seg.offset + seg.numel));
  }
}

void Ema::save_state(CheckpointWriter& w, const std::string& prefix) const {
  for (const auto& s : params_.segments())
    w.add(join_name(prefix, s.name), shadow_.rows(s.offset, s.offset + s.numel).view(s.param.shape()));
  w.meta()[prefix] = {{"updates", static_cast<uint64_t>(updates_)},
                      {"config", {{"max_decay", cfg_.max_decay}, {"power", cfg_.power}}}};
}

void Ema::load_state(const CheckpointReader& r, const std::string& prefix) {
  std::vector<ExpectedTensor> want;
  for (const auto& s : params_.segments()) want.push_back({join_name(prefix, s.name), s.param.shape()});
  r.check_matches(want, prefix + ".");
  const auto& meta = r.meta();
  if (!meta.contains(prefix) || !meta[prefix].is_object() || !meta[prefix].contains("updates") ||
      !meta[prefix]["updates"].is_number_unsigned())
    throw InputError(SourceLoc{r.path(), 0, 0, "/meta/" + prefix + "/updates"},
                     "EMA state lacks its update count (expected an unsigned integer)");
  for (const auto& s : params_.segments()) {
    Tensor dst = shadow_.rows(s.offset, s.offset + s.numel).view(s.param.shape());
    r.read_into(join_name(prefix, s.name), dst);
  }
  updates_ = meta[prefix]["updates"].get<int64_t>();
}

}  // namespace caslayout::nn
