// Feature codes (data/featcodes.h): determinism, identical jids -> identical
// codes, save/load round trip, retrieval rules, the §6 checks, bad files, and
// that the committed tables cover the sample rooms.
#include <catch2/catch.hpp>

#include <fstream>
#include <random>
#include <set>

#include "core/error.h"
#include "data/featcodes.h"
#include "data/room_loader.h"
#include "data/vocab.h"
#include "data_test_util.h"

using namespace caslayout;
using namespace caslayout::data;

namespace {

// n models in three bedroom categories, sizes drawn from a seeded generator;
// the last two share the box and category of model 0 (identical descriptors).
ModelTables synthetic_tables(int n) {
  ModelTables t;
  t.models_csv = "synthetic";
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.2, 2.0);
  const char* cats[3] = {"Nightstand", "King-size Bed", "Wardrobe"};
  for (int i = 0; i < n; ++i) {
    ModelInfo m;
    double w = u(rng), h = u(rng), d = u(rng);
    m.min = {-w / 2, 0, -d / 2};
    m.max = {w / 2, h, d / 2};
    m.category = cats[i % 3];
    m.has_bbox = m.has_category = true;
    t.models["m" + std::to_string(1000 + i)] = m;
  }
  t.models["zz1"] = t.models["m1000"];
  t.models["zz2"] = t.models["m1000"];
  return t;
}

FeatCodeOptions small_opts() {
  FeatCodeOptions o;
  o.code_size = 16;
  return o;
}

}  // namespace

TEST_CASE("feature codes: deterministic, in range, identical descriptors share codes", "[featcodes]") {
  const Vocab& v = builtin_vocab("bedroom");
  ModelTables tables = synthetic_tables(300);
  FeatCodeTable a = build_featcodes(tables, v, {}, small_opts());
  FeatCodeTable b = build_featcodes(tables, v, {}, small_opts());
  REQUIRE(a.models.size() == 302);
  for (size_t i = 0; i < a.models.size(); ++i) {
    REQUIRE(a.models[i].codes == b.models[i].codes);
    REQUIRE(a.models[i].codes.size() == 4);
    for (int c : a.models[i].codes) REQUIRE((c >= 0 && c < 16));
  }
  REQUIRE(a.find("zz1")->codes == a.find("m1000")->codes);
  REQUIRE(a.find("zz2")->codes == a.find("m1000")->codes);
  REQUIRE(a.find("m1001")->label == "double_bed");
  REQUIRE(a.find("nope") == nullptr);
  // Models.csv x, y (up), z -> half sizes (x, z, y) / 2.
  const ModelInfo& m0 = tables.models.at("m1000");
  REQUIRE(a.find("m1000")->half_size[2] == Approx((m0.max[1] - m0.min[1]) / 2).margin(1e-4));
  REQUIRE(a.find("m1000")->half_size[1] == Approx((m0.max[2] - m0.min[2]) / 2).margin(1e-4));

  FeatCodeOptions other = small_opts();
  other.seed = 2;
  FeatCodeTable c = build_featcodes(tables, v, {}, other);
  bool differs = false;
  for (size_t i = 0; i < a.models.size(); ++i) differs |= a.models[i].codes != c.models[i].codes;
  REQUIRE(differs);  // the seed matters (k-means++ draws)
}

TEST_CASE("feature codes: the data's label wins and only room models are kept", "[featcodes]") {
  const Vocab& v = builtin_vocab("bedroom");
  ModelTables tables = synthetic_tables(30);
  Room r;
  Object o;
  o.label = "kids_bed";  // the category map says double_bed
  o.jid = "m1001";
  o.obb.hx = o.obb.hy = o.obb.hz = 0.5;
  r.objects.push_back(o);
  FeatCodeTable t = build_featcodes(tables, v, {r}, small_opts());
  REQUIRE(t.models.size() == 1);
  REQUIRE(t.models[0].label == "kids_bed");
  FeatCodeOptions all = small_opts();
  all.only_room_models = false;
  REQUIRE(build_featcodes(tables, v, {r}, all).models.size() == 32);
}

TEST_CASE("feature codes: save and load reproduce the table; checks", "[featcodes]") {
  FeatCodeTable t = build_featcodes(synthetic_tables(300), builtin_vocab("bedroom"), {}, small_opts());
  const std::string path = test::scratch_dir("featcodes") + "/bedroom.json";
  save_featcodes(t, path);
  FeatCodeTable l = load_featcodes(path);
  REQUIRE(l.models.size() == t.models.size());
  for (size_t i = 0; i < t.models.size(); ++i) {
    REQUIRE(l.models[i].jid == t.models[i].jid);
    REQUIRE(l.models[i].codes == t.models[i].codes);
    for (size_t q = 0; q < t.embeddings[i].size(); ++q)
      REQUIRE(l.embeddings[i][q] == Approx(t.embeddings[i][q]).margin(1e-9));
  }
  FeatCodeChecks ck = check_featcodes(l);
  REQUIRE(ck.models == 302);
  // zz1, zz2 and m1000 are one descriptor: at most one of the three can be found.
  REQUIRE(ck.self_retrieval_top1 <= 1.0 - 2.0 / 302 + 1e-12);
  REQUIRE(ck.self_retrieval_top1 > 0.9);
  REQUIRE(ck.perplexity.size() == 4);
  for (double p : ck.perplexity) REQUIRE((p > 4 && p <= 16 + 1e-9));
  REQUIRE(ck.recon_mse < 0.5 * ck.embed_var);
}

TEST_CASE("feature codes: retrieval by codes, by size, within the class", "[featcodes]") {
  FeatCodeTable t = build_featcodes(synthetic_tables(300), builtin_vocab("bedroom"), {}, small_opts());
  const FeatModel& m = *t.find("m1004");
  Retrieval r = retrieve_model(t, m.label, m.half_size, m.codes);
  REQUIRE(r.model == &m);
  REQUIRE(r.same_cell);
  // By size: the nearest half size of the class, whatever the codes would say.
  Retrieval s = retrieve_model(t, "wardrobe", {0.5, 0.3, 1.0}, {});
  REQUIRE(s.by_size);
  REQUIRE(s.model->label == "wardrobe");
  for (size_t i : t.by_label.at("wardrobe")) {
    const auto& h = t.models[i].half_size;
    double mse = ((h[0] - 0.5) * (h[0] - 0.5) + (h[1] - 0.3) * (h[1] - 0.3) + (h[2] - 1.0) * (h[2] - 1.0)) / 3;
    REQUIRE(s.size_mse <= mse + 1e-12);
  }
  // Codes of a nightstand asked for a wardrobe: the answer is still a wardrobe.
  REQUIRE(retrieve_model(t, "wardrobe", m.half_size, m.codes).model->label == "wardrobe");
  REQUIRE(retrieve_model(t, "sofa", m.half_size, m.codes).model == nullptr);
  REQUIRE_THROWS_AS(t.decode({0, 1, 2}), InputError);
  REQUIRE_THROWS_AS(t.decode({0, 1, 2, 16}), InputError);
  float feat[4 * 16];
  for (int q = 0; q < 64; ++q) feat[q] = -1.f;
  feat[3] = feat[16 + 0] = feat[32 + 15] = feat[48 + 7] = 1.f;
  REQUIRE(codes_from_channels(feat, 4, 16) == std::vector<int>{3, 0, 15, 7});
}

TEST_CASE("feature codes: bad tables are InputErrors naming the field", "[featcodes]") {
  const std::string dir = test::scratch_dir("featcodes_bad");
  auto write = [&](const std::string& text) {
    std::ofstream(dir + "/t.json") << text;
    return dir + "/t.json";
  };
  auto message = [&](const std::string& text) {
    try {
      load_featcodes(write(text));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  REQUIRE_THAT(message("{"), Catch::Contains("not valid JSON"));
  REQUIRE_THAT(message("{\"format\": \"x\"}"), Catch::Contains("/format"));
  FeatCodeTable t = build_featcodes(synthetic_tables(40), builtin_vocab("bedroom"), {}, small_opts());
  save_featcodes(t, dir + "/good.json");
  std::ifstream in(dir + "/good.json");
  std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string bad_codes = good;
  bad_codes.replace(bad_codes.find("\"code_size\":16"), 14, "\"code_size\":8");
  REQUIRE_THAT(message(bad_codes), Catch::Contains("/centroids"));
}

TEST_CASE("feature codes: the committed tables cover the sample rooms", "[featcodes]") {
  for (const char* type : {"bedroom", "livingroom", "diningroom"}) {
    FeatCodeTable t = load_featcodes(test::samples(std::string("featcodes/") + type + ".json"));
    REQUIRE(t.room_type == type);
    REQUIRE(t.feat_dim() == 256);
    LoadOptions o;
    o.room_type = type;
    LoadReport rep;
    size_t objs = 0, coded = 0, label_match = 0;
    for (const auto& r : load_rooms(test::samples(std::string("ssr3dfront/") + type), o, &rep))
      for (const auto& ob : r.objects) {
        ++objs;
        const FeatModel* m = t.find(ob.jid);
        coded += m != nullptr;
        label_match += m && m->label == ob.label;
      }
    REQUIRE(objs > 100);
    REQUIRE(coded == objs);
    // The table takes the majority label of a jid over the whole shared set.
    REQUIRE(label_match >= objs * 95 / 100);
  }
}
