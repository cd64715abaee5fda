#include "nn/layer_norm.h"

#include "core/error.h"
#include "core/ops/layer_norm.h"

namespace caslayout::nn {

LayerNorm::LayerNorm(int64_t dim, bool affine, float eps) : dim_(dim), eps_(eps) {
  CL_CHECK(dim > 0, "LayerNorm: dim must be positive, got ", dim);
  if (affine) {
    weight_ = Var(Tensor::full(Shape{dim}, 1.f));
    bias_ = Var(Tensor::zeros(Shape{dim}));
    register_param("weight", weight_);
    register_param("bias", bias_);
  }
}

Var LayerNorm::forward(const Var& x) const {
  CL_CHECK(x.shape().ndim() >= 1 && x.shape().back() == dim_, "LayerNorm(", dim_, "): input ",
           x.shape().str());
  return layer_norm(x, weight_, bias_, eps_);
}

std::string LayerNorm::type_name() const {
  return "LayerNorm(" + std::to_string(dim_) + (weight_.defined() ? ")" : ", no affine)");
}

}  // namespace caslayout::nn
