#pragma once
// The bit mixers both generators are built from (core/rng.h's Rng, xoshiro256**,
// and diffusion/sampler_random.h's SeededRandom, xoshiro256++) and the seed
// derivations of training (train/seeds.h) and sampling (infer/pipeline.cpp).
// The two generators stay two classes on purpose: they differ only in the output
// function, and every shipped checkpoint's training and every sample's noise were
// drawn from one or the other, so folding them into one would change both.
#include <cstdint>

namespace caslayout {

// splitmix64's output for the counter value x (before its increment): a bijection
// whose outputs for nearby inputs are unrelated, used to derive seeds.
inline uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// splitmix64 as a generator over `state` (how xoshiro states are seeded).
inline uint64_t splitmix64(uint64_t& state) {
  const uint64_t out = mix64(state);
  state += 0x9e3779b97f4a7c15ULL;
  return out;
}

inline uint64_t rotl64(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

// The xoshiro256 state transition, shared by the ** and ++ variants. W is uint64_t
// or a GCC vector of them (SeededRandom's interleaved lanes); the rotation is
// spelled out so that no vector passes through a function call (its ABI depends
// on the ISA).
template <typename W>
inline void xoshiro256_advance(W& s0, W& s1, W& s2, W& s3) {
  const W t = s1 << 17;
  s2 ^= s0;
  s3 ^= s1;
  s1 ^= s2;
  s0 ^= s3;
  s2 ^= t;
  s3 = (s3 << 45) | (s3 >> 19);
}

}  // namespace caslayout
