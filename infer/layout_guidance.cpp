#include "infer/layout_guidance.h"

#include <algorithm>

#include "core/error.h"

namespace caslayout::infer {

namespace {

// Spread of the scaled translations (furniture centres in [-1, 1]): the prior std
// s_d of the damped rule (diffusion/guidance.h), for which η_t tends to w·s_d² at
// high noise and to w·σ_t²/α_t² near the clean end.
constexpr double kTranslationStd = 0.5;

// Each scene's penalty gradient is scaled down to at most this L2 norm (scaled units)
// before the step. The overlap term divides by the smaller box's volume, so a nightstand
// touching a bed has a gradient in the tens: unclipped, W = 1 threw such objects across the
// room at the high-noise steps and cut graph compliance from 72 to 46 % on the session-15
// bedroom box stage (docs/inference.md, "Layout guidance").
constexpr double kSceneGradClip = 1.0;

}  // namespace

data::LayoutPenaltyBatch layout_guidance_batch(const ModelSet& ms, const std::vector<SceneState*>& scenes,
                                               int64_t N, int64_t W, int t_off, const std::vector<uint8_t>& known) {
  const data::Bounds& fb = ms.normalizer().furniture;
  data::LayoutPenaltyBatch pb;
  pb.B = static_cast<int>(scenes.size()), pb.N = static_cast<int>(N);
  pb.ground = fb.ground, pb.z_lo = fb.z_lo, pb.z_hi = fb.z_hi;
  pb.hinge_on_truth = false;
  pb.divisor = 1;
  const size_t BN = scenes.size() * static_cast<size_t>(N);
  CL_CHECK(known.size() == BN * static_cast<size_t>(W), "layout guidance: known mask of ", known.size(), " for ", BN,
           " slots of width ", W);
  pb.truth.assign(BN * 8, 0.0);
  pb.furniture.assign(BN, 0);
  pb.free.assign(BN, 0);
  pb.weight.assign(scenes.size(), 1.0);
  pb.floors.assign(scenes.size(), {});
  for (size_t b = 0; b < scenes.size(); ++b) {
    const SceneState& sc = *scenes[b];
    if (sc.room.floor_polygon.size() >= 3) pb.floors[b] = sc.room.floor_polygon;
    for (int64_t n = 0; n < N && n < static_cast<int64_t>(sc.slots.size()); ++n) {
      const Slot& s = sc.slots[static_cast<size_t>(n)];
      if (s.kind != SlotKind::Furniture) continue;
      const size_t i = b * static_cast<size_t>(N) + static_cast<size_t>(n);
      pb.furniture[i] = 1;
      pb.free[i] = !known[i * static_cast<size_t>(W) + static_cast<size_t>(t_off)];
      data::Obb o;
      fb.unscale(s.trans, s.size, &o);
      double* t = &pb.truth[i * 8];
      t[0] = o.cx, t[1] = o.cy, t[2] = o.cz, t[3] = s.rot[0], t[4] = s.rot[1];
      t[5] = o.hx, t[6] = o.hy, t[7] = o.hz;
    }
  }
  return pb;
}

std::unique_ptr<diffusion::X0Guidance<float>> make_layout_guidance(const data::LayoutPenaltyBatch& pb, double weight,
                                                                    int64_t W, int t_off, size_t numel) {
  CL_CHECK(weight > 0, "layout guidance weight ", weight);
  const int r_off = t_off + 3;
  auto loss_grad = [&pb, W, t_off, r_off, numel](const float* x0, float* grad) -> double {
    std::fill(grad, grad + numel, 0.f);
    return data::floor_penalty(pb, x0, W, t_off, r_off, grad) + data::overlap_penalty(pb, x0, W, t_off, r_off, grad);
  };
  diffusion::GuidanceConfig gc;
  // Damped: the step shrinks with σ_t, so the last, nearly clean estimates are
  // left to the network. Weights above ~2 overshoot on the bedroom set (objects
  // pushed out of overlaps and through the far wall; docs/inference.md).
  gc.rule = diffusion::GuidanceRule::Damped;
  gc.weight = weight;
  gc.data_std = kTranslationStd;
  gc.grad_clip_norm = kSceneGradClip;
  gc.sample_size = numel / static_cast<size_t>(std::max(1, pb.B));
  return std::make_unique<diffusion::X0Guidance<float>>(gc, loss_grad, numel);
}

}  // namespace caslayout::infer
