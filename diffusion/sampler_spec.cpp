#include "diffusion/sampler_spec.h"

#include <cstdlib>

#include "core/error.h"

namespace caslayout::diffusion {

SamplerConfig parse_sampler_spec(const std::string& text, const std::string& option) {
  const SourceLoc at{"", 0, 0, option};
  const size_t colon = text.find(':');
  SamplerConfig sc;
  try {
    sc = sampler_preset(text.substr(0, colon));
  } catch (const InputError& e) {
    throw InputError(at, e.what());
  }
  if (colon == std::string::npos) return sc;
  const std::string steps = text.substr(colon + 1);
  char* end = nullptr;
  const long n = std::strtol(steps.c_str(), &end, 10);
  if (steps.empty() || *end != '\0' || n < 1 || n > 1000)
    throw InputError(at, "expected PRESET[:STEPS] with 1 <= STEPS <= 1000, found \"" + text + "\"");
  sc.num_steps = static_cast<int>(n);
  return sc;
}

}  // namespace caslayout::diffusion
