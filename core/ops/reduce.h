#pragma once
// Reductions over one dim (keepdim keeps it with size 1) or over everything.
#include "core/var.h"

namespace caslayout {

Var sum(const Var& x, int dim, bool keepdim = false);
Var mean(const Var& x, int dim, bool keepdim = false);
// Max over dim; the gradient goes to the first maximal element.
Var max(const Var& x, int dim, bool keepdim = false);
Var sum_all(const Var& x);   // -> shape [1]
Var mean_all(const Var& x);  // -> shape [1]

}  // namespace caslayout
