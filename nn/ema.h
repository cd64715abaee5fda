#pragma once
// Exponential moving average of the parameters of a ParamBuffer (docs/design/cascade.md §7,
// InstructScene's warm-up form): after the k-th update (k = 0, 1, ...)
//   shadow ← decay_k·shadow + (1 − decay_k)·params,
//   decay_k = min(max_decay, 1 − (1 + k)^(−power)),
// so the first update copies the parameters (decay_0 = 0) and the average
// lengthens as training goes on. The EMA weights are what validation and
// inference use: swap() exchanges them with the live parameters in place (call
// it again to swap back), copy_to() writes them into another module.
#include <cstdint>
#include <string>

#include "core/checkpoint_io.h"
#include "core/tensor.h"
#include "nn/module.h"
#include "nn/param_buffer.h"

namespace caslayout::nn {

struct EmaConfig {
  double max_decay = 0.9999;
  double power = 0.75;
};

class Ema {
 public:
  // The shadow starts as a copy of the current parameters.
  Ema(ParamBuffer& params, const EmaConfig& cfg = EmaConfig());
  Ema(const Ema&) = delete;
  Ema& operator=(const Ema&) = delete;

  double decay(int64_t k) const;  // decay_k as above
  void update();                  // one fused parallel pass; uses k = updates()
  int64_t updates() const { return updates_; }
  const Tensor& shadow() const { return shadow_; }
  const EmaConfig& config() const { return cfg_; }

  // Exchanges shadow and live parameter values.
  void swap();
  // Writes the EMA weights into `m`, whose named_parameters() must contain every
  // parameter of the buffer under the same names and shapes (InternalError otherwise).
  void copy_to(Module& m) const;

  // Tensors "<prefix>.<param>", meta[prefix] = {"updates": k, "config": {...}}.
  void save_state(CheckpointWriter& w, const std::string& prefix = "ema") const;
  void load_state(const CheckpointReader& r, const std::string& prefix = "ema");

 private:
  ParamBuffer& params_;
  EmaConfig cfg_;
  Tensor shadow_;
  int64_t updates_ = 0;
};

}  // namespace caslayout::nn
