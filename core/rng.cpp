#include "core/rng.h"

#include <cmath>
#include <cstring>

#include "core/error.h"
#include "core/random_bits.h"

namespace caslayout {

Rng::Rng(uint64_t seed) {
  uint64_t x = seed;
  for (auto& w : s_) w = splitmix64(x);
}

uint64_t Rng::next_u64() {
  const uint64_t result = rotl64(s_[1] * 5, 7) * 9;
  xoshiro256_advance(s_[0], s_[1], s_[2], s_[3]);
  return result;
}

float Rng::uniform() { return static_cast<float>(next_u64() >> 40) * (1.0f / 16777216.0f); }
double Rng::uniform_double() { return static_cast<double>(next_u64() >> 11) * (1.0 / 9007199254740992.0); }

double Rng::normal_double() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u1 = uniform_double(), u2 = uniform_double();
  if (u1 < 1e-300) u1 = 1e-300;
  double r = std::sqrt(-2.0 * std::log(u1));
  double a = 6.283185307179586 * u2;
  spare_ = r * std::sin(a);
  has_spare_ = true;
  return r * std::cos(a);
}

float Rng::normal() { return static_cast<float>(normal_double()); }

int64_t Rng::randint(int64_t n) {
  CL_CHECK(n > 0, "randint(", n, ")");
  // Rejection sampling removes modulo bias.
  uint64_t un = static_cast<uint64_t>(n);
  uint64_t limit = UINT64_MAX - UINT64_MAX % un;
  uint64_t x;
  do x = next_u64();
  while (x >= limit);
  return static_cast<int64_t>(x % un);
}

bool Rng::bernoulli(double p) { return uniform_double() < p; }

Rng Rng::split(uint64_t stream) const {
  Rng r(0);
  uint64_t x = s_[0] ^ (stream * 0xd1342543de82ef95ULL + 0x632be59bd9b4e019ULL);
  for (auto& w : r.s_) w = splitmix64(x) ^ s_[static_cast<size_t>(&w - r.s_.data())];
  return r;
}

Rng::State Rng::state() const {
  uint64_t bits;
  std::memcpy(&bits, &spare_, sizeof(bits));
  return {s_[0], s_[1], s_[2], s_[3], has_spare_ ? bits : 0x7ff8dead0000beefULL};
}

void Rng::set_state(const State& s) {
  for (size_t i = 0; i < 4; ++i) s_[i] = s[i];
  has_spare_ = s[4] != 0x7ff8dead0000beefULL;
  if (has_spare_) std::memcpy(&spare_, &s[4], sizeof(spare_));
}

}  // namespace caslayout
