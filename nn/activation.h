#pragma once
// The activation functions a layer config can name, applied through the core ops.
#include <optional>
#include <string>

#include "core/var.h"

namespace caslayout::nn {

enum class Activation { Gelu, Relu, Silu, Tanh };

Var activate(const Var& x, Activation a);
const char* activation_name(Activation a);  // "gelu", "relu", "silu", "tanh"
// The activation called `name`, or nullopt (configs turn that into an InputError).
std::optional<Activation> activation_from_name(const std::string& name);

}  // namespace caslayout::nn
