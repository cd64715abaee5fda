#include "diffusion/sampler_random.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "core/random_bits.h"

namespace caslayout::diffusion {

namespace {

double gauss_pdf(double x) { return std::exp(-0.5 * x * x); }  // unnormalised

// Ziggurat of 256 layers of equal area v under exp(-x²/2) (Marsaglia & Tsang).
// x[0] = v/f(r) is the width of the base layer (rectangle plus tail), x[1] = r,
// x[256] = 0; f[i] = exp(-x[i]²/2). Computed once from r, so no table is copied.
struct ZigguratTables {
  double x[257];
  double f[257];
  float xf[257];  // x rounded to float, for the float fast path
  double r;
  ZigguratTables() {
    r = 3.6541528853610088;
    const double tail = std::sqrt(std::acos(-1.0) / 2) * std::erfc(r / std::sqrt(2.0));
    const double v = r * gauss_pdf(r) + tail;
    x[0] = v / gauss_pdf(r);
    x[1] = r;
    for (int i = 1; i < 255; ++i) x[i + 1] = std::sqrt(-2 * std::log(gauss_pdf(x[i]) + v / x[i]));
    x[256] = 0;
    for (int i = 0; i < 257; ++i) f[i] = gauss_pdf(x[i]), xf[i] = float(x[i]);
  }
};

const ZigguratTables& zig() {
  static const ZigguratTables tables;
  return tables;
}

// (-1, 1) from the 52 high bits (the low 8 choose the layer).
inline double signed_unit(uint64_t bits) { return (double(bits >> 12) + 0.5) * 0x1p-51 - 1.0; }

}  // namespace

SeededRandom::SeededRandom(uint64_t seed) {
  uint64_t x = seed;
  for (auto& w : s_) w = splitmix64(x);
  for (int l = 0; l < kLanes; ++l)
    for (int w = 0; w < 4; ++w) lanes_[w][l] = splitmix64(x);
}

void SeededRandom::next_block(uint64_t* out) {
  // GCC/Clang vector extension: 8 xoshiro256++ lanes per operation (one AVX-512
  // register, or split by the compiler for narrower ISAs); same values either way.
  typedef uint64_t Lanes __attribute__((vector_size(8 * kLanes)));
  Lanes a, b, c, d;
  std::memcpy(&a, lanes_[0], sizeof a);
  std::memcpy(&b, lanes_[1], sizeof b);
  std::memcpy(&c, lanes_[2], sizeof c);
  std::memcpy(&d, lanes_[3], sizeof d);
  for (int j = 0; j < kBlock / kLanes; ++j) {
    const Lanes sum = a + d;
    const Lanes result = ((sum << 23) | (sum >> 41)) + a;  // rotl64, lane by lane
    std::memcpy(out + j * kLanes, &result, sizeof result);
    xoshiro256_advance(a, b, c, d);
  }
  std::memcpy(lanes_[0], &a, sizeof a);
  std::memcpy(lanes_[1], &b, sizeof b);
  std::memcpy(lanes_[2], &c, sizeof c);
  std::memcpy(lanes_[3], &d, sizeof d);
}

template <typename T>
void SeededRandom::fill_bulk(T* out, size_t n) {
  const ZigguratTables& z = zig();
  alignas(64) uint64_t bits[kBlock];
  alignas(64) double xs[kBlock];
  alignas(64) uint8_t ok[kBlock];
  for (size_t done = 0; done < n; done += kBlock) {
    const int m = int(std::min<size_t>(kBlock, n - done));
    next_block(bits);
    // Branch-free fast path (vectorisable): the inner rectangle of each layer.
    for (int k = 0; k < m; ++k) {
      const int i = int(bits[k] & 0xff);
      const double x = signed_unit(bits[k]) * z.x[i];
      xs[k] = x;
      ok[k] = std::fabs(x) < z.x[i + 1];
    }
    for (int k = 0; k < m; ++k)
      out[done + k] = T(ok[k] ? xs[k] : normal_slow(int(bits[k] & 0xff), signed_unit(bits[k])));
  }
}

void SeededRandom::fill_bulk_float(float* out, size_t n) {
  const ZigguratTables& z = zig();
  alignas(64) uint64_t bits[kBlock];
  alignas(64) uint32_t half[2 * kBlock];
  alignas(64) float xs[2 * kBlock];
  alignas(64) uint8_t ok[2 * kBlock];
  for (size_t done = 0; done < n; done += 2 * kBlock) {
    const int m = int(std::min<size_t>(2 * kBlock, n - done));
    next_block(bits);
    std::memcpy(half, bits, sizeof bits);
    // Two normals per 64-bit draw: per 32-bit half, 8 bits choose the layer and 23 bits
    // give u = (2k + 1) 2^-23 - 1 in (-1, 1), exact in float.
    // Into local arrays first: GCC vectorises this loop only when it can see that the
    // stores cannot alias (the caller's pointer could alias the flag bytes).
    for (int k = 0; k < 2 * kBlock; ++k) {
      const int i = int(half[k] & 0xff);
      const float u = float(int32_t(half[k] >> 9) * 2 + 1) * 0x1p-23f - 1.0f;
      const float x = u * z.xf[i];
      xs[k] = x;
      ok[k] = std::fabs(x) < z.xf[i + 1];
    }
    float* o = out + done;
    std::memcpy(o, xs, sizeof(float) * m);
    // Redo the ~1% rejected draws; scan the flags 8 at a time.
    for (int k0 = 0; k0 < m; k0 += 8) {
      uint64_t word = 0;
      std::memcpy(&word, ok + k0, 8);
      if (word == 0x0101010101010101ULL && k0 + 8 <= m) continue;
      for (int k = k0; k < std::min(m, k0 + 8); ++k)
        if (!ok[k]) {
          const float u = float(int32_t(half[k] >> 9) * 2 + 1) * 0x1p-23f - 1.0f;
          o[k] = float(normal_slow(int(half[k] & 0xff), u));
        }
    }
  }
}

uint64_t SeededRandom::next_u64() {
  const uint64_t result = rotl64(s_[0] + s_[3], 23) + s_[0];
  xoshiro256_advance(s_[0], s_[1], s_[2], s_[3]);
  return result;
}

double SeededRandom::uniform() { return double(next_u64() >> 11) * 0x1p-53; }

uint64_t SeededRandom::uniform_index(uint64_t n) {
  CL_CHECK(n > 0, "uniform_index(0)");
  // Lemire's multiply-shift with rejection: exactly uniform.
  unsigned __int128 m = (unsigned __int128)next_u64() * n;
  uint64_t low = uint64_t(m);
  if (low < n) {
    const uint64_t threshold = (0 - n) % n;
    while (low < threshold) {
      m = (unsigned __int128)next_u64() * n;
      low = uint64_t(m);
    }
  }
  return uint64_t(m >> 64);
}

double SeededRandom::normal() {
  const ZigguratTables& z = zig();
  const uint64_t bits = next_u64();
  const int i = int(bits & 0xff);
  const double u = signed_unit(bits);
  const double x = u * z.x[i];
  if (std::fabs(x) < z.x[i + 1]) return x;  // inside the layer's inner rectangle (~99%)
  return normal_slow(i, u);
}

double SeededRandom::normal_slow(int i, double u) {
  const ZigguratTables& z = zig();
  for (;;) {
    const double x = u * z.x[i];
    if (std::fabs(x) < z.x[i + 1]) return x;
    if (i == 0) {
      // Tail beyond r (Marsaglia's exponential rejection).
      double t, y;
      do {
        t = std::log(1.0 - uniform()) / z.r;  // <= 0
        y = std::log(1.0 - uniform());
      } while (-2 * y < t * t);
      return u < 0 ? t - z.r : z.r - t;
    }
    // Wedge: a uniform height in [f[i], f[i+1]] below the density?
    if (z.f[i + 1] + (z.f[i] - z.f[i + 1]) * uniform() < gauss_pdf(x)) return x;
    const uint64_t bits = next_u64();
    i = int(bits & 0xff);
    u = signed_unit(bits);
  }
}

void SeededRandom::fill_normal(double* out, size_t n) {
  if (n >= kBulkMin) return fill_bulk(out, n);
  for (size_t k = 0; k < n; ++k) out[k] = normal();
}

void SeededRandom::fill_normal(float* out, size_t n) {
  if (n >= kBulkMin) return fill_bulk_float(out, n);
  for (size_t k = 0; k < n; ++k) out[k] = float(normal());
}

}  // namespace caslayout::diffusion
