#pragma once
// The Gaussian sampler benchmark behind `caslayout bench samplers --gaussian`:
// the error tables of docs/design/samplers.md §9.3 (A: diffusers defaults, B: stochastic
// samplers, C: pure discretisation error and order, D: grid choice, plus the s = 1
// and cosine variants) measured with the exact test bed beside the doc's reference
// values, and each sampler's own cost per step on a realistic float state.
// Kept out of the CLI so tests can check the same numbers the command prints.
#include <cstddef>
#include <string>
#include <vector>

namespace caslayout::diffusion {

struct BenchCell {
  std::string column;  // "N=15", "linspace", ...
  double measured = 0;
  double reference = 0;
  double half_ulp = 0;  // half a unit of the reference's last printed digit
  bool has_reference = false;
};

struct BenchRow {
  std::string sampler;
  std::vector<BenchCell> cells;
  // Table C: observed order from the two finest grids, and the doc's value.
  bool has_order = false;
  double order = 0, order_reference = 0;
};

struct BenchTable {
  std::string id;  // "A", "B", "C", "D", "A-s1", "A-cosine"
  std::string title;
  std::string quantity;  // what the cells hold
  std::vector<BenchRow> rows;
  // Largest |measured - reference| over the cells that have a reference.
  double max_abs_diff() const;
};

std::vector<BenchTable> gaussian_error_tables();

struct StepCost {
  std::string sampler;
  int steps = 0;
  size_t numel = 0;
  double us_per_step = 0;  // sampler's own time per model evaluation (median step), model excluded
  double noise_us_per_step = 0;  // median normal-drawing time per step (stochastic samplers)
};

// Times each preset on a float state of batch x slots x dims values with a trivial
// model over at least `repeats` runs (and >= 200 steps); reports the median step.
std::vector<StepCost> sampler_step_costs(int batch, int slots, int dims, int repeats);

}  // namespace caslayout::diffusion
