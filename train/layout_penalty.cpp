#include "train/layout_penalty.h"

#include "core/error.h"

namespace caslayout::train {

namespace {

using PenaltyFn = double (*)(const data::LayoutPenaltyBatch&, const float*, int64_t, int, int, float*, double);

// The penalty as an op: its gradient w.r.t. x0 is computed with the value (the
// geometry is cheap beside the network) and scaled by dy in the backward.
Var penalty_op(const char* op, PenaltyFn fn, const Var& x0, int t_off, int r_off, const data::LayoutPenaltyBatch& pb) {
  CL_CHECK(x0.value().ndim() == 3 && x0.size(0) == pb.B && x0.size(1) == pb.N, op, ": x0 ", x0.shape().str(),
           " for a batch of (", pb.B, ", ", pb.N, ")");
  Tensor grad = Tensor::zeros(x0.shape());
  Tensor out({1});
  out[0] = static_cast<float>(fn(pb, x0.value().data(), x0.size(2), t_off, r_off, grad.data(), 1.0));
  return make_result(op, out, {x0}, [grad](const Tensor& dy, GradInputs& in) {
    float* g = in.grad_or_null(0);
    if (!g) return;
    const float s = dy[0];
    const float* d = grad.data();
    for (int64_t i = 0; i < grad.numel(); ++i) g[i] += s * d[i];
  });
}

}  // namespace

Var floor_penalty(const Var& x0, int t_off, int r_off, const data::LayoutPenaltyBatch& pb) {
  return penalty_op("floor_penalty", data::floor_penalty, x0, t_off, r_off, pb);
}

Var wall_penalty(const Var& x0, int t_off, int r_off, const data::LayoutPenaltyBatch& pb) {
  return penalty_op("wall_penalty", data::wall_penalty, x0, t_off, r_off, pb);
}

Var overlap_penalty(const Var& x0, int t_off, int r_off, const data::LayoutPenaltyBatch& pb) {
  return penalty_op("overlap_penalty", data::overlap_penalty, x0, t_off, r_off, pb);
}

}  // namespace caslayout::train
