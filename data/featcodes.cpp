#include "data/featcodes.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "data/file_util.h"

namespace caslayout::data {

namespace {

constexpr double kMinExtent = 1e-3;  // metres; guards log() against flat models

// (log w, log d, log h, log w/d, log w/h, log d/h) of full extents.
std::array<double, 6> size_features(const std::array<double, 3>& half) {
  double w = std::max(2 * half[0], kMinExtent), d = std::max(2 * half[1], kMinExtent),
         h = std::max(2 * half[2], kMinExtent);
  double lw = std::log(w), ld = std::log(d), lh = std::log(h);
  return {lw, ld, lh, lw - ld, lw - lh, ld - lh};
}

double sq(double x) { return x * x; }

double size_mse(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return (sq(a[0] - b[0]) + sq(a[1] - b[1]) + sq(a[2] - b[2])) / 3.0;
}

double cosine(const std::vector<double>& a, const std::vector<double>& b) {
  double ab = 0, aa = 0, bb = 0;
  for (size_t i = 0; i < a.size(); ++i) ab += a[i] * b[i], aa += a[i] * a[i], bb += b[i] * b[i];
  if (aa <= 0 || bb <= 0) return 0;
  return ab / std::sqrt(aa * bb);
}

// Rounded to 0.1 mm so that the stored table reproduces the embeddings exactly.
double round_size(double x) { return std::round(x * 1e4) / 1e4; }

// Seeded k-means++ initialisation, then Lloyd iterations. points: n x dim.
// Empty clusters take the point farthest from its centroid, so all K are used
// while there are at least K distinct points.
std::vector<double> kmeans(const std::vector<double>& pts, size_t n, int dim, int K, uint64_t seed, int iters,
                           std::vector<int>* assign) {
  std::mt19937_64 rng(seed);
  std::vector<double> cent(static_cast<size_t>(K) * dim, 0.0);
  auto dist2 = [&](size_t i, const double* c) {
    double s = 0;
    for (int q = 0; q < dim; ++q) s += sq(pts[i * dim + q] - c[q]);
    return s;
  };
  std::vector<double> best(n, std::numeric_limits<double>::infinity());
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  for (int k = 0; k < K; ++k) {
    size_t pick = 0;
    double total = 0;
    for (size_t i = 0; i < n; ++i) total += best[i] == std::numeric_limits<double>::infinity() ? 1.0 : best[i];
    if (k == 0 || total <= 0) {
      pick = static_cast<size_t>(unif(rng) * n) % n;
    } else {
      double r = unif(rng) * total, acc = 0;
      for (pick = 0; pick + 1 < n; ++pick) {
        acc += best[pick];
        if (acc >= r) break;
      }
    }
    std::copy(pts.begin() + pick * dim, pts.begin() + (pick + 1) * dim, cent.begin() + k * dim);
    for (size_t i = 0; i < n; ++i) best[i] = std::min(best[i], dist2(i, &cent[k * dim]));
  }
  assign->assign(n, 0);
  for (int it = 0; it <= iters; ++it) {
    bool changed = false;
    std::vector<double> d(n);
    for (size_t i = 0; i < n; ++i) {
      int arg = 0;
      double bd = dist2(i, &cent[0]);
      for (int k = 1; k < K; ++k) {
        double dd = dist2(i, &cent[k * dim]);
        if (dd < bd) bd = dd, arg = k;
      }
      if ((*assign)[i] != arg) changed = true;
      (*assign)[i] = arg;
      d[i] = bd;
    }
    if (it == iters || (!changed && it > 0)) break;
    std::vector<double> sum(cent.size(), 0.0);
    std::vector<size_t> cnt(K, 0);
    for (size_t i = 0; i < n; ++i) {
      ++cnt[(*assign)[i]];
      for (int q = 0; q < dim; ++q) sum[(*assign)[i] * dim + q] += pts[i * dim + q];
    }
    for (int k = 0; k < K; ++k) {
      if (cnt[k] == 0) {
        size_t far = static_cast<size_t>(std::max_element(d.begin(), d.end()) - d.begin());
        std::copy(pts.begin() + far * dim, pts.begin() + (far + 1) * dim, cent.begin() + k * dim);
        d[far] = 0;
        continue;
      }
      for (int q = 0; q < dim; ++q) cent[k * dim + q] = sum[k * dim + q] / cnt[k];
    }
  }
  return cent;
}

[[noreturn]] void bad(const std::string& file, const std::string& ptr, const std::string& what) {
  throw InputError(SourceLoc{file, 0, 0, ptr}, what);
}

const nlohmann::json& field(const nlohmann::json& j, const char* key, const std::string& file,
                            const std::string& ptr) {
  auto it = j.find(key);
  if (it == j.end()) bad(file, ptr + "/" + key, "missing");
  return *it;
}

template <class T>
T get_as(const nlohmann::json& j, const char* key, const std::string& file, const std::string& ptr) {
  const auto& v = field(j, key, file, ptr);
  try {
    return v.get<T>();
  } catch (const nlohmann::json::exception&) {
    bad(file, ptr + "/" + key, std::string("wrong type: ") + v.type_name());
  }
}

}  // namespace

const FeatModel* FeatCodeTable::find(const std::string& jid) const {
  auto it = std::lower_bound(models.begin(), models.end(), jid,
                             [](const FeatModel& m, const std::string& k) { return m.jid < k; });
  return it != models.end() && it->jid == jid ? &*it : nullptr;
}

std::map<std::string, std::vector<int>> FeatCodeTable::code_map() const {
  std::map<std::string, std::vector<int>> out;
  for (const auto& m : models) out[m.jid] = m.codes;
  return out;
}

std::vector<double> FeatCodeTable::descriptor(const std::array<double, 3>& half_size,
                                              const std::string& category) const {
  std::vector<double> f(6 + categories.size(), 0.0);
  auto s = size_features(half_size);
  for (int q = 0; q < 6; ++q) f[q] = (s[q] - size_mean[q]) / size_std[q];
  auto it = std::lower_bound(categories.begin(), categories.end(), category);
  if (it != categories.end() && *it == category) f[6 + (it - categories.begin())] = category_weight;
  return f;
}

std::vector<double> FeatCodeTable::embed(const FeatModel& m) const {
  auto f = descriptor(m.half_size, m.category);
  const size_t D = f.size(), E = static_cast<size_t>(embed_dim());
  std::vector<double> e(E, 0.0);
  for (size_t r = 0; r < E; ++r)
    for (size_t c = 0; c < D; ++c) e[r] += projection[r * D + c] * (f[c] - f_mean[c]);
  return e;
}

std::vector<double> FeatCodeTable::decode(const std::vector<int>& codes) const {
  if (static_cast<int>(codes.size()) != codes_per_object)
    throw InputError(detail::cat("feature codes: expected ", codes_per_object, " codes, got ", codes.size(), " (",
                                 source, ")"));
  std::vector<double> e;
  e.reserve(embed_dim());
  for (int c = 0; c < codes_per_object; ++c) {
    if (codes[c] < 0 || codes[c] >= code_size)
      throw InputError(detail::cat("feature code ", c, " is ", codes[c], ", expected 0..", code_size - 1, " (",
                                   source, ")"));
    const double* p = &centroids[c][static_cast<size_t>(codes[c]) * chunk_dim];
    e.insert(e.end(), p, p + chunk_dim);
  }
  return e;
}

void FeatCodeTable::index() {
  embeddings.clear();
  by_label.clear();
  embeddings.reserve(models.size());
  for (size_t i = 0; i < models.size(); ++i) {
    embeddings.push_back(embed(models[i]));
    by_label[models[i].label].push_back(i);
  }
}

std::vector<int> codes_from_channels(const float* feat, int codes_per_object, int code_size) {
  std::vector<int> codes(codes_per_object);
  for (int c = 0; c < codes_per_object; ++c) {
    const float* p = feat + static_cast<size_t>(c) * code_size;
    codes[c] = static_cast<int>(std::max_element(p, p + code_size) - p);
  }
  return codes;
}

FeatCodeTable build_featcodes(const ModelTables& tables, const Vocab& vocab, const std::vector<Room>& rooms,
                              const FeatCodeOptions& opt) {
  if (opt.codes_per_object <= 0 || opt.code_size <= 1 || opt.chunk_dim <= 0)
    throw InputError(detail::cat("feature codes: need codes_per_object > 0, code_size > 1, chunk_dim > 0 (got ",
                                 opt.codes_per_object, ", ", opt.code_size, ", ", opt.chunk_dim, ")"));
  FeatCodeTable t;
  t.room_type = vocab.room_type;
  t.codes_per_object = opt.codes_per_object;
  t.code_size = opt.code_size;
  t.chunk_dim = opt.chunk_dim;
  t.category_weight = opt.category_weight;
  t.seed = opt.seed;

  // The data's label (and its largest full extent, the Models.csv unit hint) per jid.
  std::map<std::string, std::map<std::string, int>> labels;
  std::map<std::string, double> hint;
  for (const auto& r : rooms)
    for (const auto& o : r.objects) {
      if (o.jid.empty()) continue;
      ++labels[o.jid][o.label];
      hint[o.jid] = std::max(hint[o.jid], 2 * std::max({o.obb.hx, o.obb.hy, o.obb.hz}));
    }

  for (const auto& [jid, info] : tables.models) {
    if (!info.has_bbox) continue;
    std::string label;
    auto lit = labels.find(jid);
    if (opt.only_room_models && !rooms.empty() && lit == labels.end()) continue;
    if (lit != labels.end()) {
      int best = 0;
      for (const auto& [l, n] : lit->second)
        if (n > best) best = n, label = l;
    } else if (info.has_category) {
      label = vocab.map_category(info.category);
    }
    if (label.empty() || vocab.class_index(label) < 0) continue;
    auto hit = hint.find(jid);
    const double unit = model_unit_scale(info, hit == hint.end() ? 0.0 : hit->second);
    FeatModel m;
    m.jid = jid;
    m.label = label;
    m.category = info.category;
    // Models.csv axes: x width, y up, z front -> (hx, hy, hz) = (x, z, y) / 2.
    const int axis[3] = {0, 2, 1};
    for (int q = 0; q < 3; ++q)
      m.half_size[q] = round_size(std::max(0.5 * (info.max[axis[q]] - info.min[axis[q]]) * unit, 0.5 * kMinExtent));
    t.models.push_back(std::move(m));
  }
  if (t.models.empty())
    throw InputError(detail::cat("feature codes: no model of ", tables.models_csv, " maps to a ", vocab.room_type,
                                 " class (", vocab.source, ")"));
  std::sort(t.models.begin(), t.models.end(), [](const FeatModel& a, const FeatModel& b) { return a.jid < b.jid; });

  for (const auto& m : t.models) t.categories.push_back(m.category);
  std::sort(t.categories.begin(), t.categories.end());
  t.categories.erase(std::unique(t.categories.begin(), t.categories.end()), t.categories.end());

  const size_t n = t.models.size();
  for (int q = 0; q < 6; ++q) {
    double s = 0, s2 = 0;
    for (const auto& m : t.models) s += size_features(m.half_size)[q];
    const double mean = s / n;
    for (const auto& m : t.models) s2 += sq(size_features(m.half_size)[q] - mean);
    t.size_mean[q] = mean;
    t.size_std[q] = std::max(std::sqrt(s2 / n), 1e-6);
  }

  // PCA of the descriptors. Not whitened: that would give the many low-variance
  // category directions the weight of the three size directions.
  const size_t D = 6 + t.categories.size();
  Eigen::MatrixXd F(n, D);
  for (size_t i = 0; i < n; ++i) {
    auto f = t.descriptor(t.models[i].half_size, t.models[i].category);
    for (size_t c = 0; c < D; ++c) F(i, c) = f[c];
  }
  Eigen::RowVectorXd mean = F.colwise().mean();
  t.f_mean.assign(mean.data(), mean.data() + D);
  Eigen::MatrixXd X = F.rowwise() - mean;
  Eigen::MatrixXd cov = (X.transpose() * X) / static_cast<double>(n);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  const size_t E = static_cast<size_t>(t.embed_dim());
  t.projection.assign(E * D, 0.0);
  // Principal component r (by decreasing variance) goes to chunk r % K at
  // position r / K, so every chunk gets a share of the size directions.
  for (size_t r = 0; r < std::min(E, D); ++r) {
    Eigen::VectorXd v = eig.eigenvectors().col(static_cast<Eigen::Index>(D - 1 - r));
    Eigen::Index arg = 0;
    v.cwiseAbs().maxCoeff(&arg);
    if (v(arg) < 0) v = -v;  // a fixed sign, so the table does not depend on the solver's
    const size_t row = (r % t.codes_per_object) * t.chunk_dim + r / t.codes_per_object;
    for (size_t c = 0; c < D; ++c) t.projection[row * D + c] = v(static_cast<Eigen::Index>(c));
  }

  t.index();
  t.centroids.resize(t.codes_per_object);
  for (int c = 0; c < t.codes_per_object; ++c) {
    std::vector<double> pts(n * t.chunk_dim);
    for (size_t i = 0; i < n; ++i)
      for (int q = 0; q < t.chunk_dim; ++q) pts[i * t.chunk_dim + q] = t.embeddings[i][c * t.chunk_dim + q];
    std::vector<int> assign;
    t.centroids[c] = kmeans(pts, n, t.chunk_dim, t.code_size, opt.seed * 1000003ull + c, opt.kmeans_iters, &assign);
    for (size_t i = 0; i < n; ++i) {
      t.models[i].codes.resize(t.codes_per_object);
      t.models[i].codes[c] = assign[i];
    }
  }
  return t;
}

void save_featcodes(const FeatCodeTable& t, const std::string& path) {
  nlohmann::json j;
  j["format"] = "caslayout-featcodes";
  j["version"] = 1;
  j["room_type"] = t.room_type;
  j["codes_per_object"] = t.codes_per_object;
  j["code_size"] = t.code_size;
  j["chunk_dim"] = t.chunk_dim;
  j["seed"] = t.seed;
  j["categories"] = t.categories;
  j["category_weight"] = t.category_weight;
  j["size_mean"] = t.size_mean;
  j["size_std"] = t.size_std;
  j["f_mean"] = t.f_mean;
  j["projection"] = t.projection;
  j["centroids"] = t.centroids;
  j["model_columns"] = {"jid", "label", "category", "hx", "hy", "hz", "codes"};
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& m : t.models) {
    auto cat = std::lower_bound(t.categories.begin(), t.categories.end(), m.category) - t.categories.begin();
    rows.push_back({m.jid, m.label, cat, m.half_size[0], m.half_size[1], m.half_size[2], m.codes});
  }
  j["models"] = std::move(rows);
  // One model per line keeps the file diff-friendly.
  std::string text = j.dump();
  std::string out;
  out.reserve(text.size() + t.models.size());
  const std::string marker = "],[\"";
  size_t pos = 0, hit;
  while ((hit = text.find(marker, pos)) != std::string::npos) {
    out.append(text, pos, hit + 2 - pos);
    out += '\n';
    pos = hit + 2;
  }
  out.append(text, pos, std::string::npos);
  out += '\n';
  write_file_atomic(path, out);
}

FeatCodeTable load_featcodes(const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_text_file(path));
  } catch (const nlohmann::json::parse_error& e) {
    bad(path, "", std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || j.value("format", "") != "caslayout-featcodes")
    bad(path, "/format", "expected \"caslayout-featcodes\"");
  if (j.value("version", 0) != 1) bad(path, "/version", "expected 1");
  FeatCodeTable t;
  t.source = path;
  t.room_type = get_as<std::string>(j, "room_type", path, "");
  t.codes_per_object = get_as<int>(j, "codes_per_object", path, "");
  t.code_size = get_as<int>(j, "code_size", path, "");
  t.chunk_dim = get_as<int>(j, "chunk_dim", path, "");
  if (t.codes_per_object <= 0 || t.code_size <= 1 || t.chunk_dim <= 0)
    bad(path, "/codes_per_object", "codes_per_object, code_size and chunk_dim must be positive");
  t.seed = get_as<uint64_t>(j, "seed", path, "");
  t.categories = get_as<std::vector<std::string>>(j, "categories", path, "");
  t.category_weight = get_as<double>(j, "category_weight", path, "");
  t.size_mean = get_as<std::array<double, 6>>(j, "size_mean", path, "");
  t.size_std = get_as<std::array<double, 6>>(j, "size_std", path, "");
  t.f_mean = get_as<std::vector<double>>(j, "f_mean", path, "");
  t.projection = get_as<std::vector<double>>(j, "projection", path, "");
  t.centroids = get_as<std::vector<std::vector<double>>>(j, "centroids", path, "");
  const size_t D = 6 + t.categories.size();
  if (t.f_mean.size() != D) bad(path, "/f_mean", detail::cat("expected ", D, " numbers (6 + categories)"));
  if (t.projection.size() != D * t.embed_dim())
    bad(path, "/projection", detail::cat("expected ", t.embed_dim(), " x ", D, " numbers"));
  for (double s : t.size_std)
    if (!(s > 0)) bad(path, "/size_std", "expected positive numbers");
  if (static_cast<int>(t.centroids.size()) != t.codes_per_object)
    bad(path, "/centroids", detail::cat("expected ", t.codes_per_object, " chunks"));
  for (size_t c = 0; c < t.centroids.size(); ++c)
    if (t.centroids[c].size() != static_cast<size_t>(t.code_size) * t.chunk_dim)
      bad(path, detail::cat("/centroids/", c), detail::cat("expected ", t.code_size, " x ", t.chunk_dim, " numbers"));
  const auto& rows = field(j, "models", path, "");
  if (!rows.is_array()) bad(path, "/models", "expected an array");
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const std::string ptr = detail::cat("/models/", i);
    if (!r.is_array() || r.size() != 7) bad(path, ptr, "expected [jid, label, category index, hx, hy, hz, codes]");
    FeatModel m;
    try {
      m.jid = r[0].get<std::string>();
      m.label = r[1].get<std::string>();
      size_t cat = r[2].get<size_t>();
      if (cat >= t.categories.size()) bad(path, ptr + "/2", "category index out of range");
      m.category = t.categories[cat];
      for (int q = 0; q < 3; ++q) m.half_size[q] = r[3 + q].get<double>();
      m.codes = r[6].get<std::vector<int>>();
    } catch (const nlohmann::json::exception&) {
      bad(path, ptr, "expected [string, string, index, number, number, number, [codes]]");
    }
    if (static_cast<int>(m.codes.size()) != t.codes_per_object)
      bad(path, ptr + "/6", detail::cat("expected ", t.codes_per_object, " codes"));
    for (int c : m.codes)
      if (c < 0 || c >= t.code_size) bad(path, ptr + "/6", detail::cat("codes must be in 0..", t.code_size - 1));
    if (!t.models.empty() && !(t.models.back().jid < m.jid)) bad(path, ptr + "/0", "models must be sorted by jid, unique");
    t.models.push_back(std::move(m));
  }
  t.index();
  return t;
}

Retrieval retrieve_model(const FeatCodeTable& t, const std::string& label, const std::array<double, 3>& half_size,
                         const std::vector<int>& codes, bool match_cell) {
  Retrieval best;
  auto it = t.by_label.find(label);
  if (it == t.by_label.end()) return best;
  best.by_size = codes.empty();
  std::vector<double> q;
  if (!codes.empty()) q = t.decode(codes);
  double best_cos = -2, best_mse = std::numeric_limits<double>::infinity();
  bool best_cell = false;
  for (size_t i : it->second) {
    const double mse = size_mse(t.models[i].half_size, half_size);
    const bool cell = match_cell && !codes.empty() && t.models[i].codes == codes;
    const double cs = codes.empty() ? 0.0 : cosine(q, t.embeddings[i]);
    bool better;
    if (codes.empty()) better = mse < best_mse;
    else if (cell != best_cell) better = cell;
    else if (cell) better = mse < best_mse;
    else better = cs > best_cos + 1e-9 || (cs > best_cos - 1e-9 && mse < best_mse);
    if (better) {
      best_cos = cs;
      best_mse = mse;
      best_cell = cell;
      best.model = &t.models[i];
    }
  }
  best.cosine = codes.empty() ? 0.0 : best_cos;
  best.size_mse = best_mse;
  best.same_cell = best_cell;
  return best;
}

FeatCodeChecks check_featcodes(const FeatCodeTable& t) {
  FeatCodeChecks ck;
  ck.models = t.models.size();
  if (t.models.empty()) return ck;
  // Models sharing a descriptor cannot be told apart by any code.
  std::map<std::vector<double>, int> same;
  for (const auto& e : t.embeddings) ++same[e];
  size_t hits = 0, unique = 0, unique_hits = 0, cos_hits = 0;
  std::map<std::pair<std::string, std::vector<int>>, int> cell;
  for (const auto& m : t.models) ++cell[{m.label, m.codes}];
  double codes_only = 0;
  double se = 0, var = 0;
  const size_t E = static_cast<size_t>(t.embed_dim());
  std::vector<double> mean(E, 0.0);
  for (const auto& e : t.embeddings)
    for (size_t q = 0; q < E; ++q) mean[q] += e[q] / t.models.size();
  for (size_t i = 0; i < t.models.size(); ++i) {
    const auto& m = t.models[i];
    const bool hit = retrieve_model(t, m.label, m.half_size, m.codes).model == &m;
    hits += hit;
    cos_hits += retrieve_model(t, m.label, m.half_size, m.codes, false).model == &m;
    codes_only += 1.0 / cell[{m.label, m.codes}];
    if (same[t.embeddings[i]] == 1) ++unique, unique_hits += hit;
    auto d = t.decode(m.codes);
    for (size_t q = 0; q < E; ++q) se += sq(d[q] - t.embeddings[i][q]), var += sq(t.embeddings[i][q] - mean[q]);
  }
  ck.self_retrieval_top1 = double(hits) / t.models.size();
  ck.self_retrieval_unique = unique ? double(unique_hits) / unique : 0.0;
  ck.codes_only_top1 = codes_only / t.models.size();
  ck.cosine_top1 = double(cos_hits) / t.models.size();
  ck.recon_mse = se / (t.models.size() * E);
  ck.embed_var = var / (t.models.size() * E);
  for (int c = 0; c < t.codes_per_object; ++c) {
    std::vector<double> cnt(t.code_size, 0.0);
    for (const auto& m : t.models) cnt[m.codes[c]] += 1;
    double h = 0;
    for (double x : cnt)
      if (x > 0) h -= (x / t.models.size()) * std::log(x / t.models.size());
    ck.perplexity.push_back(std::exp(h));
  }
  return ck;
}

}  // namespace caslayout::data
