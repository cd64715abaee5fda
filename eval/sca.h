#pragma once
// Scene classification accuracy, our substitute (docs/design/metrics.md §4): a small
// real-vs-generated classifier trained from scratch with our own framework (an
// MLP on the occupancy features instead of an ImageNet AlexNet on renders, so the
// scale differs from the paper's). Protocol: each set, in the order given, is
// split into a first half that trains and a second half that tests; each split
// is balanced to N = min(#real, #generated) by taking the first N of each.
// Features are standardised with the training split's statistics. Every seed
// re-initialises the model; it trains `epochs` epochs and is evaluated every
// `eval_every`; the seed's accuracy is the last evaluation. Reported: mean and
// standard deviation over seeds. 50 % means the sets cannot be told apart.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "eval/occupancy_features.h"

namespace caslayout::eval {

struct ScaOptions {
  int seeds = 10;
  uint64_t first_seed = 1;
  int epochs = 20;
  int eval_every = 5;
  int batch = 64;
  int hidden = 64;
  double lr = 1e-3;
  double weight_decay = 0.01;
};

struct ScaResult {
  double mean = 0, std = 0;                   // accuracy in [0, 1]
  std::vector<double> per_seed;               // last evaluation of each seed
  std::vector<std::vector<double>> curves;    // per seed, one accuracy per evaluation
  long train_per_class = 0, test_per_class = 0;
};

// Throws InputError when either set has fewer than 2 rooms (no test half).
// `progress`, if set, is called after each seed with (seeds done, accuracy).
ScaResult scene_classification_accuracy(const FeatureMatrix& real, const FeatureMatrix& gen, const ScaOptions& opt,
                                        const std::function<void(int, double)>& progress = {});

}  // namespace caslayout::eval
