#include "core/ops/embedding.h"

#include <cstring>

#include "core/error.h"

namespace caslayout {

Var embedding(const Var& weight, const IndexTensor& ids) {
  const Tensor& w = weight.value();
  CL_CHECK(w.ndim() == 2, "embedding: weight must be (V, C), got ", w.shape().str());
  CL_CHECK(ids.ndim() <= kMaxDims - 1, "embedding: ids ", ids.shape.str(), " have more than ",
           kMaxDims - 1, " dims");
  const int64_t v = w.size(0), c = w.size(1), n = ids.numel();
  for (int64_t i = 0; i < n; ++i)
    CL_CHECK(ids[i] >= 0 && ids[i] < v, "embedding: id ", ids[i], " at ", i, " outside [0, ", v, ")");
  Shape out_shape = ids.shape;
  out_shape.push_back(c);
  Tensor y(out_shape);
  for (int64_t i = 0; i < n; ++i)
    std::memcpy(y.data() + i * c, w.data() + int64_t{ids[i]} * c, static_cast<size_t>(c) * sizeof(float));
  // Backward: dW[ids[i]] += dy[i], serially so repeated ids add deterministically.
  return make_result("embedding", y, {weight}, [ids, c, n](const Tensor& dy, GradInputs& in) {
    float* dw = in.grad_or_null(0);
    if (!dw) return;
    for (int64_t i = 0; i < n; ++i) {
      float* dr = dw + int64_t{ids[i]} * c;
      const float* gr = dy.data() + i * c;
      for (int64_t j = 0; j < c; ++j) dr[j] += gr[j];
    }
  });
}

}  // namespace caslayout
