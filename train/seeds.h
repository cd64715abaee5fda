#pragma once
// Every random draw of a training step comes from generators seeded by
// (run seed, stream, index) alone, never from state carried across steps. So a
// resumed run needs only the step count to continue exactly (the "RNG state"
// of a checkpoint is the run seed plus the step), and validation draws the
// same noise at every evaluation, which makes val losses comparable.
#include <cstdint>

#include "core/random_bits.h"

namespace caslayout::train {

enum class SeedStream : uint64_t {
  DataOrder = 1,   // epoch permutation of the training rooms
  Augment = 2,     // per-batch augmentation and slot permutation
  Noise = 3,       // diffusion t and ε
  Dropout = 4,     // dropout masks, VAE posterior samples
  ValAugment = 5,
  ValNoise = 6,
  ValDropout = 7,
  Init = 8,        // parameter initialisation
};

// splitmix64 finaliser (core/random_bits.h) over the three inputs; distinct inputs give unrelated seeds.
inline uint64_t derive_seed(uint64_t seed, SeedStream stream, uint64_t index) {
  return mix64(mix64(mix64(seed) ^ static_cast<uint64_t>(stream)) ^ index);
}

}  // namespace caslayout::train
