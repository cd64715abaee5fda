#include "nn/embedding.h"

#include "core/error.h"
#include "core/ops/embedding.h"
#include "nn/init.h"

namespace caslayout::nn {

Embedding::Embedding(int64_t num, int64_t dim, Rng& rng) : num_(num), dim_(dim) {
  CL_CHECK(num > 0 && dim > 0, "Embedding: sizes must be positive, got ", num, " x ", dim);
  weight_ = Var(init::normal_tensor(Shape{num, dim}, 0.f, 1.f, rng));
  register_param("weight", weight_);
}

Var Embedding::forward(const IndexTensor& ids) const { return embedding(weight_, ids); }

std::string Embedding::type_name() const {
  return "Embedding(" + std::to_string(num_) + ", " + std::to_string(dim_) + ")";
}

}  // namespace caslayout::nn
