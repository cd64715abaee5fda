#pragma once
// The random source the samplers and the training objective draw from. It is an
// interface so that a caller can plug any seedable generator in (the product
// adapts core's Rng; tests plug deterministic or basis-vector sources), and it is
// always passed explicitly: there is no global generator.
//
// SeededRandom is the default implementation: xoshiro256++ seeded by splitmix64,
// normals by a 256-layer ziggurat (no transcendental calls on ~99% of draws).
// Bulk fills (>= kBulkMin values) run 8 interleaved xoshiro lanes and a branch-free
// ziggurat fast path that the compiler vectorises, with the rare rejections redone
// from the scalar stream, so a DDPM step over a batch-64 state stays cheap; float
// fills take two normals (23-bit uniforms) from each 64-bit draw. Same
// seed and same sequence of calls => same values, on any platform (no
// std::normal_distribution, whose algorithm is implementation-defined).
#include <array>
#include <cstddef>
#include <cstdint>

namespace caslayout::diffusion {

class RandomSource {
 public:
  virtual ~RandomSource() = default;
  // Fills out[0..n) with independent N(0, 1) draws.
  virtual void fill_normal(double* out, size_t n) = 0;
  virtual void fill_normal(float* out, size_t n) = 0;
  // Uniform integer in [0, n), n > 0.
  virtual uint64_t uniform_index(uint64_t n) = 0;
};

class SeededRandom final : public RandomSource {
 public:
  explicit SeededRandom(uint64_t seed);
  void fill_normal(double* out, size_t n) override;
  void fill_normal(float* out, size_t n) override;
  uint64_t uniform_index(uint64_t n) override;
  uint64_t next_u64();
  double uniform();  // [0, 1), 53 random bits
  double normal();

  static constexpr size_t kBulkMin = 64;
  static constexpr int kLanes = 8;
  static constexpr int kBlock = 256;  // values per bulk block

 private:
  // Rejected fast path of layer i at the signed uniform u: tail, wedge or a fresh draw.
  double normal_slow(int i, double u);
  void next_block(uint64_t* out);  // kBlock values from the lanes
  template <typename T>
  void fill_bulk(T* out, size_t n);
  void fill_bulk_float(float* out, size_t n);  // two float normals per 64-bit draw
  std::array<uint64_t, 4> s_{};                // scalar stream
  alignas(64) uint64_t lanes_[4][kLanes];      // state word w of lane l: lanes_[w][l]
};

}  // namespace caslayout::diffusion
