#pragma once
// AdamW with decoupled weight decay (Loshchilov & Hutter; torch.optim.AdamW's
// update), over a ParamBuffer: the moments m, v are flat buffers of the same
// layout, and one step is a single fused, OpenMP-parallel pass over
// params/grads/m/v that allocates nothing. Per element, at step t (1-based):
//   p ← p·(1 − lr·wd)                       [decay segment only]
//   m ← β1·m + (1 − β1)·g,   v ← β2·v + (1 − β2)·g²
//   p ← p − (lr / (1 − β1ᵗ)) · m / (sqrt(v) / sqrt(1 − β2ᵗ) + eps)
// The update is elementwise, so its result does not depend on the thread count.
//
// Requires: the ParamBuffer outlives the optimizer.
// Ensures: save_state / load_state round-trip m, v and the step count exactly,
//   so a resumed run continues bit-identically (same thread count, same data).
#include <cstdint>
#include <string>

#include "core/checkpoint_io.h"
#include "core/tensor.h"
#include "nn/param_buffer.h"

namespace caslayout::nn {

struct AdamWConfig {
  double lr = 1e-4;           // docs/design/cascade.md §7
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.02;  // docs/design/cascade.md §7 reading of "decays by 0.02"
};

class AdamW {
 public:
  AdamW(ParamBuffer& params, const AdamWConfig& cfg);
  AdamW(const AdamW&) = delete;
  AdamW& operator=(const AdamW&) = delete;

  // One update with the configured lr / with `lr` (from a schedule).
  void step();
  void step(double lr);
  int64_t step_count() const { return step_; }
  const AdamWConfig& config() const { return cfg_; }
  void set_config(const AdamWConfig& cfg);
  ParamBuffer& params() { return params_; }
  const Tensor& exp_avg() const { return m_; }
  const Tensor& exp_avg_sq() const { return v_; }

  // Tensors "<prefix>.m.<param>" and "<prefix>.v.<param>" per parameter, and
  // meta[prefix] = {"step": t, "config": {...}}.
  void save_state(CheckpointWriter& w, const std::string& prefix = "adamw") const;
  // Validates the whole set (every missing / unexpected / mis-shaped moment in
  // one InputError naming the file) and the step, then restores them. The
  // hyper-parameters stay those of this optimizer (the run's config decides).
  void load_state(const CheckpointReader& r, const std::string& prefix = "adamw");

 private:
  ParamBuffer& params_;
  AdamWConfig cfg_;
  Tensor m_, v_;
  int64_t step_ = 0;
};

}  // namespace caslayout::nn
