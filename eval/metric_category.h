#pragma once
// Category statistics of room sets: pooled class distributions and TKL
// (docs/design/metrics.md §3, ATISS `evaluate_kl_divergence_object_category.py`):
// TKL = KL(p_real ‖ q_gen) = Σ_c p(c) [ln(p(c) + 1e−6) − ln(q(c) + 1e−6)].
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

}  // namespace caslayout::eval
