// Size retrieval over the raw 3D-FUTURE tables (data/model_table.h) on tables
// made in the test: centimetre boxes are scaled, black-listed and unmapped
// models are skipped, the nearest half extents win within the class, ties go
// to the smaller jid, and broken tables give InputErrors naming the file.
#include <catch2/catch.hpp>

#include "core/error.h"
#include "data/file_util.h"
#include "data/model_table.h"
#include "data/vocab.h"
#include "tests/infer/test_output_util.h"

using namespace caslayout;

namespace {

// Models.csv row: min/max corners as the ToolBox writes them.
std::string model_row(const std::string& jid, const std::string& lo, const std::string& hi) {
  return jid + ",\"0, 0, 1\",0,\"" + lo + "\",\"" + hi + "\",\"0,0,0\",0\n";
}

std::string make_tables(const std::string& name) {
  const std::string dir = infer::test::scratch_dir(name);
  std::string models = "id,front,nmaterials,minPoint,maxPoint,aligned.dims,index\n";
  models += model_row("ns-small", "-0.2,0,-0.2", "0.2,0.5,0.2");         // half (0.2, 0.25, 0.2)
  models += model_row("ns-cm", "-30,0,-25", "30,60,25");                 // centimetres: half (0.3, 0.3, 0.25)
  models += model_row("ns-tie-b", "-0.5,0,-0.5", "0.5,1,0.5");           // two equal boxes
  models += model_row("ns-tie-a", "-0.5,0,-0.5", "0.5,1,0.5");
  models += model_row("04bb0dd5-b86a-42bf-93c9-b5710faa9e57", "-0.3,0,-0.3", "0.3,0.6,0.25");  // black-listed
  models += model_row("lamp-1", "-0.1,0,-0.1", "0.1,2,0.1");             // category not mapped for bedrooms
  models += model_row("bed-1", "-0.9,0,-1.05", "0.9,1,1.05");
  std::string cats = "index,model_id,category,super-category\n";
  for (const char* j : {"ns-small", "ns-cm", "ns-tie-b", "ns-tie-a", "04bb0dd5-b86a-42bf-93c9-b5710faa9e57"})
    cats += std::string("0,") + j + ",Nightstand,Cabinet/Shelf/Desk\n";
  cats += "0,lamp-1,Floor Lamp,Lighting\n0,bed-1,King-size Bed,Bed\n";
  data::write_file_atomic(dir + "/Models.csv", models);
  data::write_file_atomic(dir + "/ModelCategoryMapping.csv", cats);
  return dir;
}

data::Obb box(double hx, double hy, double hz) { return {0, 0, hz, hx, hy, hz, 0}; }

}  // namespace

TEST_CASE("size retrieval: units, black list, class, nearest, ties", "[infer][output][models]") {
  const data::Vocab& vocab = data::builtin_vocab("bedroom");
  data::ModelTable t = data::load_model_table(make_tables("models_table"), vocab);
  REQUIRE(t.by_class.count("nightstand"));
  CHECK(t.by_class.at("nightstand").size() == 4);  // the black-listed one is gone
  CHECK(t.n_models == 5);                          // 4 nightstands + the bed; the floor lamp maps to nothing
  for (const auto& c : t.by_class.at("nightstand"))
    if (c.jid == "ns-cm") {
      CHECK(c.half[0] == Approx(0.3));
      CHECK(c.half[1] == Approx(0.3));
      CHECK(c.half[2] == Approx(0.25));
    }
  // (hx, hy, hz) of the box = model (x, z, y) halves.
  CHECK(data::nearest_model_by_size(t, "nightstand", box(0.21, 0.19, 0.26)) == "ns-small");
  CHECK(data::nearest_model_by_size(t, "nightstand", box(0.3, 0.25, 0.3)) == "ns-cm");
  CHECK(data::nearest_model_by_size(t, "nightstand", box(0.5, 0.5, 0.5)) == "ns-tie-a");
  CHECK(data::nearest_model_by_size(t, "double_bed", box(0.2, 0.2, 0.2)) == "bed-1");  // the only bed
  CHECK(data::nearest_model_by_size(t, "wardrobe", box(0.5, 0.3, 1.0)).empty());

  data::Room r;
  r.room_type = "bedroom";
  r.objects.push_back({"nightstand", box(0.2, 0.2, 0.25), ""});
  r.objects.push_back({"wardrobe", box(0.5, 0.3, 1.0), ""});
  CHECK(data::assign_models_by_size(&r, t) == 1);
  CHECK(r.objects[0].jid == "ns-small");
}

TEST_CASE("size retrieval: missing or broken tables are InputErrors naming the file", "[infer][output][models]") {
  const data::Vocab& vocab = data::builtin_vocab("bedroom");
  const std::string dir = infer::test::scratch_dir("models_broken");
  CHECK_THROWS_WITH(data::load_model_table(dir, vocab), Catch::Contains("Models.csv"));
  data::write_file_atomic(dir + "/Models.csv", std::string("id,front\nx,y\n"));
  CHECK_THROWS_WITH(data::load_model_table(dir + "/Models.csv", vocab), Catch::Contains("ModelCategoryMapping.csv"));
  data::write_file_atomic(dir + "/ModelCategoryMapping.csv", std::string("index,model_id,category,super-category\n"));
  CHECK_THROWS_WITH(data::load_model_table(dir, vocab), Catch::Contains("minPoint"));
  CHECK_THROWS_AS(data::load_model_table(dir + "/nothing_here", vocab), InputError);
}
