#pragma once
// Timestep lists and the level path a sampler walks (docs/design/samplers.md §4.2-§4.5).
// Rounding follows numpy (half to even, std::nearbyint) and values are computed
// as k * step like numpy's linspace, so lists match diffusers entry for entry;
// `trailing` yields exactly N entries (the float-arange N+1 quirk is not copied).
#include <vector>

#include "diffusion/sampler_config.h"
#include "diffusion/schedule.h"

namespace caslayout::diffusion {

// DDPM/DDIM lists (§4.2): N timesteps, descending.
std::vector<int> single_step_timesteps(Spacing spacing, int num_train_steps, int num_steps,
                                       int steps_offset = 0);
// DPM-Solver++/UniPC lists (§4.3): N timesteps built from N+1 points with the last dropped.
// t_last = num_train_steps unless lambda_min_clipped truncates the tail.
std::vector<int> multistep_timesteps(Spacing spacing, int num_train_steps, int t_last,
                                     int num_steps, int steps_offset = 0);

// Step i evaluates the model at from[i] and moves the state to to[i]. For the
// multistep solvers to[i] == from[i+1] and to.back() is the final level (§4.5);
// for DDIM with ddim_prev_by_stride the destinations need not be listed points.
struct SamplerGrid {
  std::vector<Level> from;
  std::vector<Level> to;
  int num_steps() const { return int(from.size()); }
};

// Throws InputError when the configuration yields timesteps outside the schedule.
SamplerGrid build_grid(const Schedule& schedule, const SamplerConfig& config);

}  // namespace caslayout::diffusion
