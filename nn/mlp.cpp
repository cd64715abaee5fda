#include "nn/mlp.h"

#include "core/error.h"

namespace caslayout::nn {

Mlp::Mlp(const std::vector<int64_t>& widths, Activation act, Rng& rng, bool activate_last, bool bias)
    : widths_(widths), act_(act), activate_last_(activate_last) {
  CL_CHECK(widths.size() >= 2, "Mlp: needs at least an input and an output width");
  for (size_t i = 0; i + 1 < widths.size(); ++i) layers_.emplace(widths[i], widths[i + 1], rng, bias);
  register_module("layers", layers_);
}

Var Mlp::forward(const Var& x) const {
  Var h = x;
  for (size_t i = 0; i < layers_.size(); ++i) {
    h = layers_[i].forward(h);
    if (i + 1 < layers_.size() || activate_last_) h = activate(h, act_);
  }
  return h;
}

std::string Mlp::type_name() const {
  std::string s = "Mlp(";
  for (size_t i = 0; i < widths_.size(); ++i) s += (i ? " -> " : "") + std::to_string(widths_[i]);
  return s + ", " + activation_name(act_) + ")";
}

}  // namespace caslayout::nn
