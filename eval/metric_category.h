#pragma once
// Category statistics of room sets: pooled class distributions and TKL
// (docs/design/metrics.md §3, ATISS `evaluate_kl_divergence_object_category.py`):
// TKL = KL(p_real ‖ q_gen) = Σ_c p(c) [ln(p(c) + 1e−6) − ln(q(c) + 1e−6)].
#include <array>
#include <string>
#include <vector>

#include "data/layout.h"
#include "data/vocab.h"

namespace caslayout::eval {

// Objects per class of one room (vocabulary order). Throws InputError naming the
// room and the label when a label is not in the vocabulary.
std::vector<int> class_counts(const data::Room& room, const data::Vocab& vocab);

// Fraction of all objects of all rooms per class; all zeros when there is no object.
std::vector<double> class_distribution(const std::vector<data::Room>& rooms, const data::Vocab& vocab);

// KL(p ‖ q) with ATISS's 1e−6 smoothing, natural log. Requires equal sizes.
double category_kl(const std::vector<double>& p, const std::vector<double>& q);

// Per class, the fraction of rooms holding 0, 1, 2 and 3 or more of it. TKL pools
// objects over rooms, so a sampler that draws each slot's class on its own scores
// well while giving a quarter of its bedrooms two beds (issue #21, session 16); these
// histograms see that.
constexpr int kCountBins = 4;
using CountHistogram = std::vector<std::array<double, kCountBins>>;  // [class][bin]
CountHistogram count_histograms(const std::vector<data::Room>& rooms, const data::Vocab& vocab);

// Count KL: Σ_c w(c) KL(h_p(c) ‖ h_q(c)) over the count bins, 1e−6 smoothing as TKL,
// with w = the real class frequencies (so it stays on TKL's scale and rare classes
// do not dominate). Requires equal sizes.
double count_kl(const CountHistogram& p, const CountHistogram& q, const std::vector<double>& w);

}  // namespace caslayout::eval
