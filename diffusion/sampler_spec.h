#pragma once
// "PRESET[:STEPS]", the sampler spec of `bench samplers --samplers` and `sample --box-sampler`.
#include <string>

#include "diffusion/sampler_config.h"

namespace caslayout::diffusion {

// The preset (sampler_preset) with its step count when one is given, 1 to 1000.
// Throws InputError located at `option` (its message reads "<option>: ...").
SamplerConfig parse_sampler_spec(const std::string& text, const std::string& option);

}  // namespace caslayout::diffusion
