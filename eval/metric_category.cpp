#include "eval/metric_category.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace caslayout::eval {

std::vector<int> class_counts(const data::Room& room, const data::Vocab& vocab) {
  std::vector<int> n(size_t(vocab.num_classes()), 0);
  for (size_t i = 0; i < room.objects.size(); ++i) {
    int c = vocab.class_index(room.objects[i].label);
    if (c < 0)
      throw InputError(SourceLoc{room.uid, 0, 0, "objects/" + std::to_string(i) + "/label"},
                       "expected a " + vocab.room_type + " class, found \"" + room.objects[i].label + "\"");
    ++n[size_t(c)];
  }
  return n;
}

std::vector<double> class_distribution(const std::vector<data::Room>& rooms, const data::Vocab& vocab) {
  std::vector<double> p(size_t(vocab.num_classes()), 0.0);
  double total = 0;
  for (const auto& r : rooms) {
    auto n = class_counts(r, vocab);
    for (size_t c = 0; c < n.size(); ++c) p[c] += n[c], total += n[c];
  }
  if (total > 0)
    for (auto& v : p) v /= total;
  return p;
}

double category_kl(const std::vector<double>& p, const std::vector<double>& q) {
  CL_CHECK(p.size() == q.size(), "category_kl: ", p.size(), " vs ", q.size(), " classes");
  double kl = 0;
  for (size_t c = 0; c < p.size(); ++c) kl += p[c] * (std::log(p[c] + 1e-6) - std::log(q[c] + 1e-6));
  return kl;
}

CountHistogram count_histograms(const std::vector<data::Room>& rooms, const data::Vocab& vocab) {
  CountHistogram h(size_t(vocab.num_classes()), std::array<double, kCountBins>{});
  if (rooms.empty()) return h;
  for (const auto& r : rooms) {
    const auto n = class_counts(r, vocab);
    for (size_t c = 0; c < n.size(); ++c) h[c][size_t(std::min(n[c], kCountBins - 1))] += 1.0;
  }
  for (auto& bins : h)
    for (auto& v : bins) v /= double(rooms.size());
  return h;
}

double count_kl(const CountHistogram& p, const CountHistogram& q, const std::vector<double>& w) {
  CL_CHECK(p.size() == q.size() && p.size() == w.size(), "count_kl: ", p.size(), ", ", q.size(), " and ", w.size(),
           " classes");
  double kl = 0;
  for (size_t c = 0; c < p.size(); ++c) {
    const std::vector<double> pc(p[c].begin(), p[c].end()), qc(q[c].begin(), q[c].end());
    kl += w[c] * category_kl(pc, qc);
  }
  return kl;
}

}  // namespace caslayout::eval
