#include "nn/ada_ln.h"

#include "core/error.h"
#include "core/ops/elementwise.h"
#include "nn/ada_norm_op.h"

namespace caslayout::nn {

AdaLN::AdaLN(int64_t dim, int64_t t_dim, Rng& rng, float eps) : dim_(dim), eps_(eps), proj_(t_dim, 2 * dim, rng) {
  register_module("proj", proj_);
}

Var AdaLN::forward(const Var& x, const Var& tau) const { return forward_activated(x, gelu(tau)); }

Var AdaLN::forward_activated(const Var& x, const Var& gelu_tau) const {
  CL_CHECK(gelu_tau.shape().ndim() == 2 && x.shape().ndim() >= 2 && gelu_tau.size(0) == x.size(0),
           "AdaLN: tau ", gelu_tau.shape().str(), " must be (B, t_dim) for x ", x.shape().str());
  return ada_layer_norm(x, proj_.forward(gelu_tau), eps_);
}

std::string AdaLN::type_name() const {
  return "AdaLN(" + std::to_string(dim_) + ", t_dim " + std::to_string(proj_.in_features()) + ")";
}

}  // namespace caslayout::nn
