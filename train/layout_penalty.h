#pragma once
// The box stage's geometric training terms on its x̂0 (data/layout_penalty.h has
// the geometry): hinged against the room's real layout, each room weighted by
// ᾱ_t (x̂0 from a very noisy x_t is a blurred mean whose overlaps mean nothing,
// as in DiffuScene's IoU loss) and divided by the number of predicted objects.
#include "core/var.h"
#include "data/layout_penalty.h"

namespace caslayout::train {

// x0: (B, N, W) the predicted clean block; translation in channels
// [t_off, t_off + 3), (cos, sin) in [r_off, r_off + 2). Each returns [1] and
// backpropagates into x0 only.
Var floor_penalty(const Var& x0, int t_off, int r_off, const data::LayoutPenaltyBatch& pb);
Var overlap_penalty(const Var& x0, int t_off, int r_off, const data::LayoutPenaltyBatch& pb);
// The corners at a wall in the real room held at their distance to it (data::wall_penalty).
Var wall_penalty(const Var& x0, int t_off, int r_off, const data::LayoutPenaltyBatch& pb);

}  // namespace caslayout::train
