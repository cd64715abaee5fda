#include "nn/linear.h"

#include <cmath>

#include "core/error.h"
#include "core/ops/matmul.h"
#include "nn/init.h"

namespace caslayout::nn {

Linear::Linear(int64_t in, int64_t out, Rng& rng, bool bias) : in_(in), out_(out) {
  CL_CHECK(in > 0 && out > 0, "Linear: sizes must be positive, got ", in, " -> ", out);
  Tensor w(Shape{out, in});
  init::linear_default(w, rng);
  weight_ = Var(w);
  register_param("weight", weight_);
  if (bias) {
    const float a = static_cast<float>(1.0 / std::sqrt(static_cast<double>(in)));
    bias_ = Var(init::uniform_tensor(Shape{out}, -a, a, rng));
    register_param("bias", bias_);
  }
}

Var Linear::forward(const Var& x) const {
  CL_CHECK(x.shape().ndim() >= 1 && x.shape().back() == in_, "Linear(", in_, " -> ", out_, "): input ",
           x.shape().str(), " does not end in ", in_);
  return linear(x, weight_, bias_);
}

std::string Linear::type_name() const {
  return "Linear(" + std::to_string(in_) + " -> " + std::to_string(out_) + (bias_.defined() ? ")" : ", no bias)");
}

}  // namespace caslayout::nn
