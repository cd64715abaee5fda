#pragma once
// Sinusoidal codes: the timestep embedding and the slot positional code.
// Both are [cos(p·f_0..f_{h-1}) ; sin(p·f_0..f_{h-1})] (cos half first) with
// h = width/2 and f_k = period^(−k/h). They are constants of the input (no
// gradient), computed in double and rounded once.
//  - timestep: period 1e4, width 128 (docs/design/cascade.md §3); the value fed in (n, n/T,
//    (n+1)/T) is the caller's model setting.
//  - slot code: period fixed at n_max by the caller, never the batch's padded
//    length (docs/design/cascade.md §2: InstructScene's batch-dependent period is a quirk).
#include <cstdint>

#include "core/rng.h"
#include "core/tensor.h"
#include "nn/linear.h"
#include "nn/module.h"

namespace caslayout::nn {

// positions: (P) -> (P, width).  Requires: width even and positive, period > 0.
Tensor sinusoidal_code(const Tensor& positions, int64_t width, double period);
// t: (B) -> (B, width), period 1e4 unless given.
Tensor timestep_embedding(const Tensor& t, int64_t width, double period = 1e4);
// -> (n_slots, width): row i codes slot index i.
Tensor slot_positional_code(int64_t n_slots, int64_t width, double period);
// -> (n_slots, width): row i = [cos(i f_k) ; sin(i f_k)], f_k = 2π(k+1)/n_slots
// (k < width/2), the harmonics of the n_slots-periodic index. With width/2 >=
// n_slots/2 every two rows are about equally far apart (exactly, for width/2 >=
// n_slots - 1), unlike the geometric code, where neighbouring slots nearly coincide.
Tensor harmonic_slot_code(int64_t n_slots, int64_t width);

// Timestep MLP (docs/design/cascade.md §3): sinusoid(width) -> Linear(width, hidden) -> GELU
// -> Linear(hidden, out). Children "fc1", "fc2".
class TimestepEmbedding : public Module {
 public:
  TimestepEmbedding(int64_t width, int64_t hidden, int64_t out, Rng& rng, double period = 1e4);
  // t: (B) timestep values -> (B, out)
  Var forward(const Tensor& t) const;
  std::string type_name() const override;
  int64_t width() const { return width_; }

 private:
  int64_t width_;
  double period_;
  Linear fc1_, fc2_;
};

}  // namespace caslayout::nn
