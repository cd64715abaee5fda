#pragma once
// Layout guidance of the box stage (S4): while sampling, every x̂0 is moved down
// the gradient of the floor and overlap penalties (data/layout_penalty.h, without
// the hinge: there is no real room to compare with), with the damped step rule
// of diffusion/guidance.h. PhyScene's room-layout and collision guidance, on our
// geometry. Off by default; `caslayout sample ... --layout-guidance W`.
//
// The penalty is summed over objects (not averaged), so each object's push does
// not depend on how many share its room.
#include <cstdint>
#include <memory>
#include <vector>

#include "data/layout_penalty.h"
#include "diffusion/guidance.h"
#include "infer/model_set.h"
#include "infer/scene_state.h"

namespace caslayout::infer {

// The penalty batch of S4's state: sizes from the slots (S2 or given), poses of
// the slots whose translation is given (`known` over the sampler's state, layout
// [B, N, W]), floors from the scenes' rooms. W, t_off: the state's width and the
// translation's channel offset (the rotation follows it).
data::LayoutPenaltyBatch layout_guidance_batch(const ModelSet& ms, const std::vector<SceneState*>& scenes,
                                               int64_t N, int64_t W, int t_off, const std::vector<uint8_t>& known);

// The x0 guidance for S4 (weight > 0). The batch must outlive the returned object.
std::unique_ptr<diffusion::X0Guidance<float>> make_layout_guidance(const data::LayoutPenaltyBatch& pb, double weight,
                                                                    int64_t W, int t_off, size_t numel);

}  // namespace caslayout::infer
