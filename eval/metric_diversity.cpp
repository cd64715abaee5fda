#include "eval/metric_diversity.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <tuple>

#include "eval/box_geometry.h"
#include "eval/metric_category.h"

namespace caslayout::eval {

LayoutIou layout_iou(const data::Room& a, const data::Room& b) {
  struct Cand {
    double dist;
    size_t i, j;
  };
  std::vector<Cand> cands;
  for (size_t i = 0; i < a.objects.size(); ++i)
    for (size_t j = 0; j < b.objects.size(); ++j) {
      if (a.objects[i].label != b.objects[j].label) continue;
      const auto &p = a.objects[i].obb, &q = b.objects[j].obb;
      cands.push_back({std::hypot(p.cx - q.cx, p.cy - q.cy, p.cz - q.cz), i, j});
    }
  // Greedy nearest-centre matching; ties fall back to the stored order so the
  // result does not depend on the sort's stability.
  std::sort(cands.begin(), cands.end(), [](const Cand& x, const Cand& y) {
    return std::tie(x.dist, x.i, x.j) < std::tie(y.dist, y.i, y.j);
  });
  std::vector<char> used_a(a.objects.size(), 0), used_b(b.objects.size(), 0);
  LayoutIou r;
  long matched = 0;
  for (const auto& c : cands) {
    if (used_a[c.i] || used_b[c.j]) continue;
    used_a[c.i] = used_b[c.j] = 1;
    ++matched;
    r.aabb += iou_aabb(a.objects[c.i].obb, b.objects[c.j].obb);
    r.obb += iou_obb(a.objects[c.i].obb, b.objects[c.j].obb);
  }
  long items = long(a.objects.size() + b.objects.size()) - matched;
  if (items > 0) r.aabb /= double(items), r.obb /= double(items);
  return r;
}

DiversityTally nearest_reference_iou(const std::vector<data::Room>& gen, const std::vector<data::Room>& ref,
                                     const data::Vocab& vocab) {
  DiversityTally t;
  if (ref.empty()) return t;
  std::vector<std::vector<int>> ref_counts;
  ref_counts.reserve(ref.size());
  for (const auto& r : ref) ref_counts.push_back(class_counts(r, vocab));
  for (const auto& g : gen) {
    auto gc = class_counts(g, vocab);
    long best_d = -1;
    std::vector<size_t> closest;
    for (size_t k = 0; k < ref.size(); ++k) {
      long d = 0;
      for (size_t c = 0; c < gc.size(); ++c) d += std::labs(long(gc[c]) - ref_counts[k][c]);
      if (best_d < 0 || d < best_d) best_d = d, closest.assign(1, k);
      else if (d == best_d) closest.push_back(k);
    }
    LayoutIou best;
    bool have = false;
    for (size_t k : closest) {
      LayoutIou s = layout_iou(g, ref[k]);
      ++t.pairs;
      if (!have || s.aabb > best.aabb) best = s, have = true;
    }
    t.aabb += best.aabb;
    t.obb += best.obb;
    ++t.items;
  }
  if (t.items) t.aabb /= double(t.items), t.obb /= double(t.items);
  return t;
}

DiversityTally within_group_iou(const std::vector<data::Room>& rooms, const Groups& groups) {
  DiversityTally t;
  for (const auto& g : groups) {
    if (g.size() < 2) continue;
    LayoutIou sum;
    long n = 0;
    for (size_t x = 0; x < g.size(); ++x)
      for (size_t y = x + 1; y < g.size(); ++y) {
        LayoutIou s = layout_iou(rooms[g[x]], rooms[g[y]]);
        sum.aabb += s.aabb, sum.obb += s.obb, ++n;
      }
    t.aabb += sum.aabb / double(n);
    t.obb += sum.obb / double(n);
    t.pairs += n;
    ++t.items;
  }
  if (t.items) t.aabb /= double(t.items), t.obb /= double(t.items);
  return t;
}

std::string source_uid(const std::string& uid, const std::string& sep) {
  if (sep.empty()) return uid;
  size_t p = uid.rfind(sep);
  return p == std::string::npos ? uid : uid.substr(0, p);
}

Groups groups_by_source(const std::vector<data::Room>& rooms, const std::string& sep) {
  std::map<std::string, std::vector<size_t>> by;
  for (size_t i = 0; i < rooms.size(); ++i)
    if (!sep.empty() && rooms[i].uid.rfind(sep) != std::string::npos) by[source_uid(rooms[i].uid, sep)].push_back(i);
  Groups g;
  for (auto& [k, v] : by)
    if (v.size() >= 2) g.push_back(std::move(v));
  return g;
}

Groups groups_by_object_list(const std::vector<data::Room>& rooms, const data::Vocab& vocab) {
  std::map<std::vector<int>, std::vector<size_t>> by;
  for (size_t i = 0; i < rooms.size(); ++i) by[class_counts(rooms[i], vocab)].push_back(i);
  Groups g;
  for (auto& [k, v] : by)
    if (v.size() >= 2) g.push_back(std::move(v));
  return g;
}

}  // namespace caslayout::eval
