#include "core/ops/dropout.h"

#include "core/error.h"

namespace caslayout {

Var dropout(const Var& x, float p, bool training, Rng& rng) {
  CL_CHECK(p >= 0.f && p < 1.f, "dropout: p must be in [0, 1), got ", p);
  if (!training || p == 0.f) return x;
  const Tensor& xv = x.value();
  const int64_t n = xv.numel();
  const float keep_scale = 1.f / (1.f - p);
  // The mask holds 0 or 1/(1-p) per element; y = x ⊙ mask and dx = dy ⊙ mask.
  // Drawn serially so a seeded Rng gives the same mask at any thread count.
  Tensor mask(xv.shape());
  for (int64_t i = 0; i < n; ++i) mask[i] = rng.uniform() < p ? 0.f : keep_scale;
  Tensor y(xv.shape());
  y.vec() = xv.vec() * mask.vec();
  return make_result("dropout", y, {x}, [mask, n](const Tensor& dy, GradInputs& in) {
    float* dx = in.grad_or_null(0);
    if (!dx) return;
    VecMap(dx, n) += dy.vec() * mask.vec();
  });
}

}  // namespace caslayout
