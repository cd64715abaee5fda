#include "nn/feed_forward.h"

#include "core/ops/elementwise.h"
#include "nn/geglu_op.h"

namespace caslayout::nn {

GeluFfn::GeluFfn(int64_t dim, int64_t hidden, Rng& rng) : fc1_(dim, hidden, rng), fc2_(hidden, dim, rng) {
  register_module("fc1", fc1_);
  register_module("fc2", fc2_);
}

Var GeluFfn::forward(const Var& x) const { return fc2_.forward(gelu(fc1_.forward(x))); }

std::string GeluFfn::type_name() const {
  return "GeluFfn(" + std::to_string(fc1_.in_features()) + ", hidden " + std::to_string(fc1_.out_features()) + ")";
}

GegluFfn::GegluFfn(int64_t dim, int64_t hidden, Rng& rng) : proj_(dim, 2 * hidden, rng), out_(hidden, dim, rng) {
  register_module("proj", proj_);
  register_module("out", out_);
}

Var GegluFfn::forward(const Var& x) const { return out_.forward(geglu(proj_.forward(x))); }

std::string GegluFfn::type_name() const {
  return "GegluFfn(" + std::to_string(proj_.in_features()) + ", hidden " + std::to_string(out_.in_features()) + ")";
}

}  // namespace caslayout::nn
