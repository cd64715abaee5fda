#include "eval/evaluate.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/rng.h"
#include "eval/feature_distance.h"
#include "eval/metric_category.h"
#include "eval/metric_contact.h"
#include "eval/metric_diversity.h"
#include "eval/metric_overlap.h"
#include "eval/metric_relations.h"
#include "relation/relation_config.h"

namespace caslayout::eval {

const std::vector<std::string>& metric_names() {
  static const std::vector<std::string> names = {"tkl",       "iou",       "out", "walk", "contact", "openings",
                                                 "relations", "diversity", "fd",  "kid",  "sca"};
  return names;
}

std::vector<std::string> parse_metric_list(const std::string& list) {
  std::vector<std::string> out;
  if (list.empty() || list == "all") return metric_names();
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    const auto& names = metric_names();
    if (std::find(names.begin(), names.end(), item) == names.end()) {
      std::string valid;
      for (const auto& n : names) valid += (valid.empty() ? "" : ", ") + n;
      throw InputError(SourceLoc{"", 0, 0, "--metrics"},
                       "expected a comma-separated list of " + valid + " (or all), found \"" + item + "\"");
    }
    if (std::find(out.begin(), out.end(), item) == out.end()) out.push_back(item);
  }
  if (out.empty()) throw InputError(SourceLoc{"", 0, 0, "--metrics"}, "expected at least one metric, found \"" + list + "\"");
  return out;
}

namespace {

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

class Builder {
 public:
  Builder(const EvalInputs& in, const EvalConfig& cfg) : in_(in), cfg_(cfg) {
    // row() hands out references; the table never grows past this, so they stay valid.
    rep_.rows.reserve(64);
  }

  EvalReport run();

 private:
  bool want(const std::string& m) const {
    const auto& ms = cfg_.metrics.empty() ? metric_names() : cfg_.metrics;
    return std::find(ms.begin(), ms.end(), m) != ms.end();
  }
  void log(const std::string& s) const {
    if (cfg_.log) cfg_.log(s);
  }
  MetricRow& row(const std::string& key, const std::string& label, const std::string& unit, double scale,
                 bool substitute = false) {
    CL_CHECK(rep_.rows.size() < rep_.rows.capacity(), "evaluate: more rows than reserved");
    MetricRow r;
    r.key = key, r.label = label, r.unit = unit, r.scale = scale, r.substitute = substitute;
    rep_.rows.push_back(r);
    return rep_.rows.back();
  }
  void categories();
  void features();
  void overlap();
  void bounds();
  void walk();
  void contact();
  void openings();
  void relations();
  void diversity();

  const EvalInputs& in_;
  const EvalConfig& cfg_;
  EvalReport rep_;
  nlohmann::json details_ = nlohmann::json::object();
};

void Builder::categories() {
  const auto& vocab = *in_.vocab;
  auto p = class_distribution(*in_.real, vocab);
  auto q = class_distribution(*in_.gen, vocab);
  row("tkl", "TKL", "×10²", 100).gen = category_kl(p, q);
  if (in_.real_test && !in_.real_test->empty())
    row("tkl_test", "TKL (vs test only)", "×10²", 100).gen = category_kl(class_distribution(*in_.real_test, vocab), q);
  const CountHistogram hp = count_histograms(*in_.real, vocab), hq = count_histograms(*in_.gen, vocab);
  auto& ck = row("count_kl", "count KL", "×10²", 100);
  ck.gen = count_kl(hp, hq, p);
  ck.note = "objects per room of each class (0/1/2/3+), weighted by class frequency";
  nlohmann::json d, counts;
  for (int c = 0; c < vocab.num_classes(); ++c) {
    const size_t i = size_t(c);
    d[vocab.classes[i]] = {{"real", p[i]}, {"gen", q[i]}};
    counts[vocab.classes[i]] = {{"real", hp[i]}, {"gen", hq[i]}};
  }
  details_["tkl"] = {{"direction", "KL(real || generated)"}, {"class_frequencies", d}};
  details_["count_kl"] = {{"direction", "KL(real || generated) per class, weighted by the real class frequency"},
                          {"bins", {"0", "1", "2", "3+"}},
                          {"rooms_with_count", counts}};
}

void Builder::features() {
  const bool fd = want("fd"), kid = want("kid"), sca = want("sca");
  if (!fd && !kid && !sca) return;
  log(detail::cat("eval: occupancy features of ", in_.real->size(), " real and ", in_.gen->size(), " generated rooms"));
  FeatureMatrix fr = occupancy_features(*in_.real, *in_.vocab, cfg_.occupancy);
  FeatureMatrix fg = occupancy_features(*in_.gen, *in_.vocab, cfg_.occupancy);
  const int dims = occupancy_dims(*in_.vocab, cfg_.occupancy);
  nlohmann::json feat = {{"dims", dims},
                         {"grid", cfg_.occupancy.grid},
                         {"raster", cfg_.occupancy.raster},
                         {"extent_m", cfg_.occupancy.extent > 0 ? cfg_.occupancy.extent : render_extent(in_.vocab->room_type)}};
  details_["features"] = feat;
  if ((fd || kid) && (fr.size() < 2 || fg.size() < 2)) {
    if (fd) row("fd_occ", "FD_occ", "", 1, true).note = "needs 2+ rooms per set";
    if (kid) row("kid_occ", "KID_occ", "×10³", 1e3, true).note = "needs 2+ rooms per set";
  } else if (fd || kid) {
    Eigen::MatrixXd xr = to_matrix(fr), xg = to_matrix(fg);
    if (fd) {
      log("eval: FD_occ");
      Pca pca = fit_pca(xr, cfg_.fd_dims);
      auto& r = row("fd_occ", "FD_occ", "", 1, true);
      r.gen = frechet_distance(pca.project(xr), pca.project(xg));
      r.note = detail::cat("PCA ", pca.components.cols(), " of ", dims, " dims, fitted on real");
      details_["fd_occ"] = {{"pca_dims", pca.components.cols()}};
    }
    if (kid) {
      log(detail::cat("eval: KID_occ (", cfg_.kid_subsets, " subsets)"));
      Rng rng(cfg_.seed);
      KidResult k = kernel_distance(xr, xg, cfg_.kid_subsets, cfg_.kid_max_subset, rng);
      auto& r = row("kid_occ", "KID_occ", "×10³", 1e3, true);
      r.gen = k.kid;
      r.note = detail::cat(k.subsets, " subsets of ", k.subset_size);
      details_["kid_occ"] = {{"subset_size", k.subset_size}, {"subsets", k.subsets}, {"subset_std", k.subset_std},
                             {"seed", cfg_.seed}};
    }
    // The same two distances with the test split alone as the real set (the PCA
    // of FD stays the one fitted on all real features, so the rows are comparable).
    if (in_.real_test && in_.real_test->size() >= 2) {
      Eigen::MatrixXd xt = to_matrix(occupancy_features(*in_.real_test, *in_.vocab, cfg_.occupancy));
      if (fd) {
        Pca pca = fit_pca(xr, cfg_.fd_dims);
        row("fd_occ_test", "FD_occ (vs test only)", "", 1, true).gen = frechet_distance(pca.project(xt), pca.project(xg));
      }
      if (kid) {
        Rng rng(cfg_.seed);
        auto& r = row("kid_occ_test", "KID_occ (vs test only)", "×10³", 1e3, true);
        r.gen = kernel_distance(xt, xg, cfg_.kid_subsets, cfg_.kid_max_subset, rng).kid;
      }
    }
  }
  if (sca) {
    if (fr.size() < 2 || fg.size() < 2) {
      row("sca", "SCA", "%", 100, true).note = "needs 2+ rooms per set";
      return;
    }
    log(detail::cat("eval: SCA, ", cfg_.sca.seeds, " seeds x ", cfg_.sca.epochs, " epochs"));
    ScaResult s = scene_classification_accuracy(fr, fg, cfg_.sca, [&](int done, double acc) {
      log(detail::cat("eval: SCA seed ", done, "/", cfg_.sca.seeds, ": ", std::lround(acc * 1000) / 10.0, " %"));
    });
    auto& r = row("sca", "SCA", "%", 100, true);
    r.gen = s.mean;
    r.gen_std = s.std;
    r.note = detail::cat("MLP on occupancy, ", s.per_seed.size(), " seeds, ", s.train_per_class, "+", s.train_per_class,
                         " train / ", s.test_per_class, "+", s.test_per_class, " test");
    details_["sca"] = {{"per_seed", s.per_seed},
                       {"curves", s.curves},
                       {"train_per_class", s.train_per_class},
                       {"test_per_class", s.test_per_class},
                       {"seeds", cfg_.sca.seeds},
                       {"first_seed", cfg_.sca.first_seed},
                       {"epochs", cfg_.sca.epochs},
                       {"eval_every", cfg_.sca.eval_every},
                       {"batch", cfg_.sca.batch},
                       {"hidden", cfg_.sca.hidden},
                       {"lr", cfg_.sca.lr},
                       {"weight_decay", cfg_.sca.weight_decay}};
  }
}

void Builder::overlap() {
  log("eval: pairwise IoU");
  OverlapTally g = pairwise_overlap(*in_.gen);
  OverlapTally r = cfg_.reference_column ? pairwise_overlap(*in_.real) : OverlapTally{};
  auto& a = row("iou_aabb", "IoU (AABB)", "%", 100);
  auto note = detail::cat(g.rooms, " scenes with a pair");
  a.gen = g.rooms ? g.aabb : kNoValue;
  a.real = cfg_.reference_column && r.rooms ? r.aabb : kNoValue;
  a.note = note;
  auto& o = row("iou_obb", "IoU (exact OBB)", "%", 100);
  o.gen = g.rooms ? g.obb : kNoValue;
  o.real = cfg_.reference_column && r.rooms ? r.obb : kNoValue;
  o.note = note;
  details_["iou"] = {{"rooms", g.rooms}, {"rooms_without_pairs", g.rooms_without_pairs}};
}

void Builder::bounds() {
  log("eval: R_out");
  BoundsTally g = out_of_bounds(*in_.gen, cfg_.bounds);
  BoundsTally r = cfg_.reference_column ? out_of_bounds(*in_.real, cfg_.bounds) : BoundsTally{};
  auto note = detail::cat(g.objects, " objects");
  if (g.rooms_without_floor) note += detail::cat(", ", g.rooms_without_floor, " rooms without floor skipped");
  auto& a = row("r_out", "R_out (PS raster)", "%", 100);
  a.gen = g.objects ? g.rate_raster() : kNoValue;
  a.real = r.objects ? r.rate_raster() : kNoValue;
  a.note = note;
  auto& b = row("r_out_exact", "R_out (exact)", "%", 100);
  b.gen = g.objects ? g.rate_exact() : kNoValue;
  b.real = r.objects ? r.rate_exact() : kNoValue;
  b.note = detail::cat(">", cfg_.bounds.area_frac * 100, "% area or >", cfg_.bounds.penetration_m * 100, " cm out");
  details_["r_out"] = {{"objects", g.objects},       {"out_raster", g.out_raster},
                       {"out_exact", g.out_exact},   {"rooms", g.rooms},
                       {"rooms_without_floor", g.rooms_without_floor}};
}

void Builder::walk() {
  log("eval: R_walk");
  WalkTally g = walkable(*in_.gen, cfg_.walk);
  WalkTally r = cfg_.reference_column ? walkable(*in_.real, cfg_.walk) : WalkTally{};
  auto& a = row("r_walk", "R_walk (paper, 0.5 m)", "%", 100);
  a.gen = g.rooms ? g.paper : kNoValue;
  a.real = r.rooms ? r.paper : kNoValue;
  a.note = detail::cat("largest component, ", cfg_.walk.resolution_m * 100, " cm grid, ", g.rooms, " rooms");
  auto& b = row("r_walk_ps", "R_walk (PhyScene, 0.3 m)", "%", 100);
  b.gen = g.rooms ? g.ps : kNoValue;
  b.real = r.rooms ? r.ps : kNoValue;
  b.note = "first-labelled component (PS quirk)";
  details_["r_walk"] = {{"rooms", g.rooms}, {"rooms_without_floor", g.rooms_without_floor}};
}

void Builder::contact() {
  log("eval: wall contact");
  const ContactOptions opt;
  ContactTally g = wall_contact(*in_.gen, opt);
  ContactTally r = cfg_.reference_column ? wall_contact(*in_.real, opt) : ContactTally{};
  auto rate = [](const ContactTally& t, long n) { return t.objects ? t.rate(n) : kNoValue; };
  auto& a = row("wall_contact", "wall contact", "%", 100);
  a.gen = rate(g, g.touching);
  a.real = rate(r, r.touching);
  a.note = detail::cat("within ", opt.touch_m * 100, " cm of a wall, ", g.objects, " objects below ", opt.max_centre_height,
                       " m");
  auto& b = row("wall_cross", "into a wall", "%", 100);
  b.gen = rate(g, g.crossing);
  b.real = rate(r, r.crossing);
  b.note = detail::cat("a corner more than ", opt.touch_m * 100, " cm outside the floor");
  auto& c = row("wall_float", "free of walls", "%", 100);
  c.gen = rate(g, g.floating);
  c.real = rate(r, r.floating);
  c.note = detail::cat("every corner more than ", opt.float_m * 100, " cm inside");
  details_["wall_contact"] = {{"objects", g.objects}, {"rooms", g.rooms}, {"rooms_without_floor", g.rooms_without_floor}};
}

void Builder::openings() {
  log("eval: door/window overlap");
  OpeningsTally g = openings_overlap(*in_.gen, cfg_.openings);
  OpeningsTally r = cfg_.reference_column ? openings_overlap(*in_.real, cfg_.openings) : OpeningsTally{};
  auto val = [](long n, double v) { return n ? v : kNoValue; };
  auto& a = row("openings", "door/window overlap", "%", 100);
  a.gen = val(g.n_doors + g.n_windows, g.all);
  a.real = val(r.n_doors + r.n_windows, r.all);
  a.note = g.n_doors + g.n_windows ? detail::cat(g.n_doors, " doors, ", g.n_windows, " windows")
                                   : std::string("no doors or windows in the rooms");
  auto& d = row("openings_door", "  door zones", "%", 100);
  d.gen = val(g.n_doors, g.doors);
  d.real = val(r.n_doors, r.doors);
  auto& w = row("openings_window", "  window zones", "%", 100);
  w.gen = val(g.n_windows, g.windows);
  w.real = val(r.n_windows, r.windows);
  details_["openings"] = {{"doors", g.n_doors},
                          {"windows", g.n_windows},
                          {"rooms_with_openings", g.rooms_with_openings},
                          {"window_depth_m", cfg_.openings.window_depth_m}};
}

void Builder::relations() {
  const auto kRows = relation::kNumReportRows;
  if (!in_.extractor) {
    row("compliance", "relation compliance", "%", 100).note = "no relation extractor configured";
    return;
  }
  log("eval: relation compliance");
  ComplianceTally g, r;
  bool have_g = false;
  std::string mode;
  if (!in_.gen_graphs.empty()) {
    g = relation_compliance(*in_.gen, in_.gen_graphs, *in_.extractor);
    have_g = g.rooms > 0;
    mode = "input graphs from " + in_.graphs_source;
  } else if (in_.gen_graphs_self) {
    g = self_compliance(*in_.gen, *in_.extractor);
    have_g = true;
    mode = "self (each room against its own extraction)";
  }
  if (cfg_.reference_column) r = self_compliance(*in_.real, *in_.extractor);
  auto rate = [](const relation::RowCount& c) { return c.total ? c.rate() : kNoValue; };
  nlohmann::json counts = nlohmann::json::object();
  auto& all = row("compliance", "relation compliance", "%", 100);
  all.gen = have_g ? rate(g.report.overall()) : kNoValue;
  all.real = cfg_.reference_column ? rate(r.report.overall()) : kNoValue;
  all.note = have_g ? mode + detail::cat(", ", g.rooms, " rooms") : "no input graphs (--graphs)";
  for (int k = 0; k < kRows; ++k) {
    auto rr = relation::ReportRow(k);
    std::string name = relation::report_row_name(rr);
    auto& x = row("compliance_" + name, "  " + name, "%", 100);
    x.gen = have_g ? rate(g.report[rr]) : kNoValue;
    x.real = cfg_.reference_column ? rate(r.report[rr]) : kNoValue;
    counts[name] = {{"gen_satisfied", g.report[rr].satisfied}, {"gen_total", g.report[rr].total},
                    {"real_satisfied", r.report[rr].satisfied}, {"real_total", r.report[rr].total}};
  }
  details_["compliance"] = {{"mode", mode},
                            {"rooms", g.rooms},
                            {"rooms_without_graph", g.rooms_without_graph},
                            {"edges", counts},
                            {"extractor", nlohmann::json::parse(relation::relation_config_to_json(in_.extractor->config()))}};
}

void Builder::diversity() {
  log("eval: diversity IoU");
  const auto& vocab = *in_.vocab;
  DiversityTally n = nearest_reference_iou(*in_.gen, *in_.real, vocab);
  auto& a = row("diversity_nearest", "diversity: nearest real (AABB)", "%", 100);
  a.gen = n.items ? n.aabb : kNoValue;
  a.note = "closest object list, most similar layout";
  auto& b = row("diversity_nearest_obb", "diversity: nearest real (OBB)", "%", 100);
  b.gen = n.items ? n.obb : kNoValue;

  Groups groups = groups_by_source(*in_.gen, cfg_.sample_separator);
  std::string how = "samples of one room (uid before '" + cfg_.sample_separator + "')";
  if (groups.empty()) {
    groups = groups_by_object_list(*in_.gen, vocab);
    how = "rooms with one object list";
  }
  DiversityTally w = within_group_iou(*in_.gen, groups);
  DiversityTally wr;
  if (cfg_.reference_column) wr = within_group_iou(*in_.real, groups_by_object_list(*in_.real, vocab));
  auto& c = row("diversity_group", "diversity: within group (AABB)", "%", 100);
  c.gen = w.items ? w.aabb : kNoValue;
  c.real = wr.items ? wr.aabb : kNoValue;
  c.note = detail::cat(how, ", ", w.items, " groups");
  auto& d = row("diversity_group_obb", "diversity: within group (OBB)", "%", 100);
  d.gen = w.items ? w.obb : kNoValue;
  d.real = wr.items ? wr.obb : kNoValue;
  details_["diversity"] = {{"nearest_rooms", n.items}, {"nearest_pairs_scored", n.pairs}, {"groups", how},
                           {"gen_groups", w.items}, {"gen_group_pairs", w.pairs}, {"real_groups", wr.items}};
}

EvalReport Builder::run() {
  if (!in_.real || in_.real->empty()) throw InputError(SourceLoc{in_.real_source, 0, 0, "--real"}, "expected real rooms, found none");
  if (!in_.gen || in_.gen->empty()) throw InputError(SourceLoc{in_.gen_source, 0, 0, "--gen"}, "expected generated rooms, found none");
  CL_CHECK(in_.vocab, "evaluate: no vocabulary");
  const std::string& type = in_.vocab->room_type;
  auto check_type = [&](const std::vector<data::Room>& rooms, const std::string& src, const char* flag) {
    for (const auto& r : rooms)
      if (!r.room_type.empty() && r.room_type != type)
        throw InputError(SourceLoc{src, 0, 0, flag},
                         "expected " + type + " rooms only, found room " + r.uid + " of type " + r.room_type);
  };
  check_type(*in_.real, in_.real_source, "--real");
  check_type(*in_.gen, in_.gen_source, "--gen");
  rep_.room_type = type;

  if (want("tkl")) categories();
  if (want("fd") || want("kid") || want("sca")) features();
  if (want("iou")) overlap();
  if (want("out")) bounds();
  if (want("walk")) walk();
  if (want("contact")) contact();
  if (want("openings")) openings();
  if (want("relations")) relations();
  if (want("diversity")) diversity();

  nlohmann::json metrics = nlohmann::json::object();
  for (const auto& r : rep_.rows)
    metrics[r.key] = {{"label", r.label},         {"value", num(r.gen)}, {"std", num(r.gen_std)},
                      {"reference", num(r.real)}, {"unit", r.unit},      {"display_scale", r.scale},
                      {"substitute", r.substitute}, {"note", r.note}};
  auto objects = [](const std::vector<data::Room>& rooms) {
    long n = 0;
    for (const auto& r : rooms) n += long(r.objects.size());
    return n;
  };
  rep_.json = {{"format", "caslayout-metrics"},
               {"version", 1},
               {"room_type", type},
               {"real", {{"source", in_.real_source}, {"rooms", in_.real->size()}, {"objects", objects(*in_.real)}}},
               {"real_test_rooms", in_.real_test ? in_.real_test->size() : 0},
               {"generated", {{"source", in_.gen_source}, {"rooms", in_.gen->size()}, {"objects", objects(*in_.gen)}}},
               {"config",
                {{"seed", cfg_.seed},
                 {"kid_subsets", cfg_.kid_subsets},
                 {"kid_max_subset", cfg_.kid_max_subset},
                 {"fd_pca_dims", cfg_.fd_dims},
                 {"walk", {{"width_m", cfg_.walk.width_m}, {"resolution_m", cfg_.walk.resolution_m},
                           {"max_centre_height_m", cfg_.walk.max_centre_height}, {"ps_robot_width_m", cfg_.walk.ps_robot_width_m}}},
                 {"out", {{"area_frac", cfg_.bounds.area_frac}, {"penetration_m", cfg_.bounds.penetration_m}}},
                 {"sample_separator", cfg_.sample_separator}}},
               {"metrics", metrics},
               {"details", details_}};
  return rep_;
}

}  // namespace

EvalReport evaluate(const EvalInputs& in, const EvalConfig& cfg) { return Builder(in, cfg).run(); }

}  // namespace caslayout::eval
