#pragma once
// Finite-difference gradient checker used by every test folder (STYLE B4).
// f = Σ out ⊙ R for a fixed random R (accumulated in double), so one backward
// gives every input gradient. Central differences with eps = eps_scale·max(1,|x|).
// An element fails only if rel > rel_tol AND abs > abs_tol. Inputs' grads are
// pre-filled with 1 before backward to prove the op adds (+=) rather than assigns.
#include <functional>
#include <string>
#include <vector>

#include "core/rng.h"
#include "core/var.h"

namespace caslayout {

struct GradCheckOptions {
  double eps_scale = 1e-3;
  double rel_tol = 1e-2;
  double abs_tol = 1e-3;
  double mean_rel_tol = 1e-3;  // bound on the mean relative error over checked elements
  int max_elems = 512;         // all elements up to this many per input, then a seeded sample
  uint64_t seed = 1234;
};

struct GradCheckReport {
  bool ok = true;
  std::string text;  // human-readable summary of failures (op, input, index, values)
  double max_rel = 0, mean_rel = 0;
  int checked = 0;
};

// `fn` builds the op's output from `inputs` (the Vars whose grads are checked).
GradCheckReport grad_check(const std::string& name, const std::function<Var(std::vector<Var>&)>& fn,
                           std::vector<Var> inputs, const GradCheckOptions& opt = {});

// Random tensor with entries uniform in [lo, hi).
Tensor random_tensor(const Shape& shape, Rng& rng, float lo = -1.f, float hi = 1.f);
// Max |a - b| / max(1e-12, max|b|) over all entries (relative to b's scale).
double max_rel_diff(const Tensor& a, const Tensor& b);

}  // namespace caslayout
