#include "nn/activation.h"

#include "core/error.h"
#include "core/ops/elementwise.h"

namespace caslayout::nn {

Var activate(const Var& x, Activation a) {
  switch (a) {
    case Activation::Gelu: return gelu(x);
    case Activation::Relu: return relu(x);
    case Activation::Silu: return silu(x);
    case Activation::Tanh: return tanh(x);
  }
  CL_CHECK(false, "activate: unknown activation ", static_cast<int>(a));
  return x;
}

const char* activation_name(Activation a) {
  switch (a) {
    case Activation::Gelu: return "gelu";
    case Activation::Relu: return "relu";
    case Activation::Silu: return "silu";
    case Activation::Tanh: return "tanh";
  }
  return "?";
}

std::optional<Activation> activation_from_name(const std::string& name) {
  for (Activation a : {Activation::Gelu, Activation::Relu, Activation::Silu, Activation::Tanh})
    if (name == activation_name(a)) return a;
  return std::nullopt;
}

}  // namespace caslayout::nn
