#pragma once
// The two position-wise feed-forward networks of the transformer blocks.
//   GeluFfn  (PyTorch reference, docs/design/performance.md §3): fc2(GELU(fc1 x)),
//            fc1: C -> hidden, fc2: hidden -> C.
//   GegluFfn (stage denoiser, docs/design/cascade.md §3): out(a ⊙ GELU(g)) with [a ; g] = proj x,
//            proj: C -> 2·hidden, out: hidden -> C, hidden = 4C by default.
// All linears carry a bias (the parameter table of docs/design/cascade.md §3 counts them).
#include <cstdint>

#include "core/rng.h"
#include "nn/linear.h"
#include "nn/module.h"

namespace caslayout::nn {

class GeluFfn : public Module {
 public:
  GeluFfn(int64_t dim, int64_t hidden, Rng& rng);
  // x: (..., C) -> (..., C)
  Var forward(const Var& x) const;
  std::string type_name() const override;

 private:
  Linear fc1_, fc2_;
};

class GegluFfn : public Module {
 public:
  GegluFfn(int64_t dim, int64_t hidden, Rng& rng);
  // x: (..., C) -> (..., C)
  Var forward(const Var& x) const;
  std::string type_name() const override;

 private:
  Linear proj_, out_;
};

}  // namespace caslayout::nn
