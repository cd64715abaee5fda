#pragma once
// Explicit, seedable random number generator (no globals: every function that
// draws takes an Rng&). xoshiro256** core seeded via splitmix64; its state is 4
// words so checkpoints can store and restore it exactly.
#include <array>
#include <cstdint>

namespace caslayout {

class Rng {
 public:
  explicit Rng(uint64_t seed = 0x5eed);
  uint64_t next_u64();
  float uniform();                 // [0, 1)
  double uniform_double();         // [0, 1)
  float normal();                  // N(0, 1), Box-Muller (pairs cached)
  double normal_double();
  int64_t randint(int64_t n);      // uniform in [0, n), n > 0
  bool bernoulli(double p);
  // An independent stream (e.g. one per data-loader worker or per MPI rank).
  Rng split(uint64_t stream) const;

  using State = std::array<uint64_t, 5>;  // 4 state words + cached-normal flag/bits
  State state() const;
  void set_state(const State& s);

 private:
  std::array<uint64_t, 4> s_{};
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace caslayout
