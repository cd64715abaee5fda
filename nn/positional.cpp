#include "nn/positional.h"

#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/ops/elementwise.h"

namespace caslayout::nn {

Tensor sinusoidal_code(const Tensor& positions, int64_t width, double period) {
  CL_CHECK(width > 0 && width % 2 == 0, "sinusoidal_code: width must be even and positive, got ", width);
  CL_CHECK(period > 0, "sinusoidal_code: period must be positive, got ", period);
  CL_CHECK(positions.ndim() == 1, "sinusoidal_code: positions must be 1-D, got ", positions.shape().str());
  const int64_t p = positions.size(0), half = width / 2;
  Tensor out(Shape{p, width});
  std::vector<double> freq(static_cast<size_t>(half));
  for (int64_t k = 0; k < half; ++k)
    freq[static_cast<size_t>(k)] = std::pow(period, -static_cast<double>(k) / static_cast<double>(half));
  for (int64_t i = 0; i < p; ++i) {
    const double pos = positions[i];
    float* row = out.data() + i * width;
    for (int64_t k = 0; k < half; ++k) {
      const double a = pos * freq[static_cast<size_t>(k)];
      row[k] = static_cast<float>(std::cos(a));
      row[half + k] = static_cast<float>(std::sin(a));
    }
  }
  return out;
}

Tensor timestep_embedding(const Tensor& t, int64_t width, double period) {
  return sinusoidal_code(t, width, period);
}

Tensor slot_positional_code(int64_t n_slots, int64_t width, double period) {
  CL_CHECK(n_slots > 0, "slot_positional_code: n_slots must be positive, got ", n_slots);
  Tensor idx(Shape{n_slots});
  for (int64_t i = 0; i < n_slots; ++i) idx[i] = static_cast<float>(i);
  return sinusoidal_code(idx, width, period);
}

Tensor harmonic_slot_code(int64_t n_slots, int64_t width) {
  CL_CHECK(n_slots > 0, "harmonic_slot_code: n_slots must be positive, got ", n_slots);
  CL_CHECK(width > 0 && width % 2 == 0, "harmonic_slot_code: width must be even and positive, got ", width);
  const int64_t half = width / 2;
  const double two_pi = 6.283185307179586476925286766559;
  Tensor out(Shape{n_slots, width});
  for (int64_t i = 0; i < n_slots; ++i)
    for (int64_t k = 0; k < half; ++k) {
      // (i (k+1)) mod n_slots keeps the angle exact for large products.
      const double a = two_pi * double((i * (k + 1)) % n_slots) / double(n_slots);
      out[i * width + k] = static_cast<float>(std::cos(a));
      out[i * width + half + k] = static_cast<float>(std::sin(a));
    }
  return out;
}

TimestepEmbedding::TimestepEmbedding(int64_t width, int64_t hidden, int64_t out, Rng& rng, double period)
    : width_(width), period_(period), fc1_(width, hidden, rng), fc2_(hidden, out, rng) {
  CL_CHECK(width > 0 && width % 2 == 0, "TimestepEmbedding: width must be even, got ", width);
  register_module("fc1", fc1_);
  register_module("fc2", fc2_);
}

Var TimestepEmbedding::forward(const Tensor& t) const {
  return fc2_.forward(gelu(fc1_.forward(Var(timestep_embedding(t, width_, period_)))));
}

std::string TimestepEmbedding::type_name() const {
  return "TimestepEmbedding(" + std::to_string(width_) + " -> " + std::to_string(fc1_.out_features()) + " -> " +
         std::to_string(fc2_.out_features()) + ")";
}

}  // namespace caslayout::nn
