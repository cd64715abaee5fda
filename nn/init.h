#pragma once
// Seeded parameter initialisers. Every draw comes from the caller's Rng, so a
// model built twice from the same seed is bit-identical (STYLE B5: randomness
// only from an explicit Rng&). Layers use the PyTorch defaults unless noted, so
// that networks start from the same distributions as their Python ancestors.
#include <cstdint>

#include "core/rng.h"
#include "core/tensor.h"

namespace caslayout::nn::init {

// Entries uniform in [lo, hi).
void uniform(Tensor& t, float lo, float hi, Rng& rng);
// Entries N(mean, std²).
void normal(Tensor& t, float mean, float std, Rng& rng);
// w: (out, in). U(±gain·sqrt(6 / (in + out))).
void xavier_uniform(Tensor& w, Rng& rng, float gain = 1.f);
// w: (out, in). torch.nn.Linear's default: U(±1/sqrt(in)) (kaiming_uniform with a = sqrt(5)).
void linear_default(Tensor& w, Rng& rng);

// A new tensor of `shape` drawn with the initialisers above.
Tensor uniform_tensor(const Shape& shape, float lo, float hi, Rng& rng);
Tensor normal_tensor(const Shape& shape, float mean, float std, Rng& rng);

}  // namespace caslayout::nn::init
