#include "nn/init.h"

#include <cmath>

#include "core/error.h"

namespace caslayout::nn::init {

void uniform(Tensor& t, float lo, float hi, Rng& rng) {
  CL_CHECK(lo <= hi, "init::uniform: lo ", lo, " > hi ", hi);
  float* p = t.data();
  for (int64_t i = 0; i < t.numel(); ++i) p[i] = lo + (hi - lo) * rng.uniform();
}

void normal(Tensor& t, float mean, float std, Rng& rng) {
  CL_CHECK(std >= 0.f, "init::normal: negative std ", std);
  float* p = t.data();
  for (int64_t i = 0; i < t.numel(); ++i) p[i] = mean + std * rng.normal();
}

void xavier_uniform(Tensor& w, Rng& rng, float gain) {
  CL_CHECK(w.ndim() == 2, "init::xavier_uniform: weight must be (out, in), got ", w.shape().str());
  const double a = gain * std::sqrt(6.0 / static_cast<double>(w.size(0) + w.size(1)));
  uniform(w, static_cast<float>(-a), static_cast<float>(a), rng);
}

void linear_default(Tensor& w, Rng& rng) {
  CL_CHECK(w.ndim() == 2 && w.size(1) > 0, "init::linear_default: weight must be (out, in), got ",
           w.shape().str());
  const float a = static_cast<float>(1.0 / std::sqrt(static_cast<double>(w.size(1))));
  uniform(w, -a, a, rng);
}

Tensor uniform_tensor(const Shape& shape, float lo, float hi, Rng& rng) {
  Tensor t(shape);
  uniform(t, lo, hi, rng);
  return t;
}

Tensor normal_tensor(const Shape& shape, float mean, float std, Rng& rng) {
  Tensor t(shape);
  normal(t, mean, std, rng);
  return t;
}

}  // namespace caslayout::nn::init
