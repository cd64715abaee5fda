#include "diffusion/conditioning.h"

#include "core/error.h"

namespace caslayout::diffusion {

template <typename S>
PartialConditioning<S>::PartialConditioning(ConditioningMode mode,
                                            const std::vector<uint8_t>& known_mask,
                                            std::vector<S> values, ReplaceNoise noise,
                                            RandomSource* rng)
    : mode_(mode), noise_mode_(noise), rng_(rng), values_(std::move(values)) {
  CL_CHECK(known_mask.size() == values_.size(), "known mask of ", known_mask.size(), " for ",
           values_.size(), " values");
  for (size_t i = 0; i < known_mask.size(); ++i)
    if (known_mask[i]) known_.push_back(i);
  if (mode_ == ConditioningMode::Replace) {
    CL_CHECK(rng_ != nullptr, "replacement conditioning needs a random source");
    e_.assign(values_.size(), S(0));
  }
}

template <typename S>
void PartialConditioning<S>::apply(S* x, const XtInfo& info) {
  if (mode_ == ConditioningMode::HeldClean || info.is_final || info.level.clean()) {
    for (size_t i : known_) x[i] = values_[i];
    return;
  }
  // Replace: known entries follow the forward process of a point mass at y.
  if (noise_mode_ == ReplaceNoise::Fresh || info.event == XtEvent::Initial)
    rng_->fill_normal(e_.data(), e_.size());
  const S a = S(info.level.alpha), s = S(info.level.sigma);
  for (size_t i : known_) x[i] = a * values_[i] + s * e_[i];
}

template class PartialConditioning<float>;
template class PartialConditioning<double>;

}  // namespace caslayout::diffusion
