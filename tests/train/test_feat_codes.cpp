// Feature codes in training (train/feat_codes.h): the CPU configs point at the
// committed tables, the batches carry the ±1 code one-hots of coded objects, and
// a table of another room type is refused.
#include <catch2/catch.hpp>

#include <filesystem>

#include "core/error.h"
#include "data/featcodes.h"
#include "train/feat_codes.h"
#include "train/train_data.h"
#include "train_test_util.h"

using namespace caslayout;
using namespace caslayout::train;

TEST_CASE("feature codes: the CPU configs name the committed tables", "[train][featcodes]") {
  for (const char* room : {"bedroom", "livingroom", "diningroom"}) {
    TrainConfig c = load_train_config(std::string(CASLAYOUT_SOURCE_DIR) + "/configs/train/" + room + "_cpu.json");
    REQUIRE(std::filesystem::exists(c.featcodes_path));
    REQUIRE(std::filesystem::path(c.featcodes_path).filename() == std::string(room) + ".json");
    REQUIRE(c.resolved["data"]["featcodes"] == c.featcodes_path);
  }
}

TEST_CASE("feature codes: batches carry the codes of the table", "[train][featcodes]") {
  TrainConfig cfg = testing::tiny_config();
  cfg.featcodes_path = std::string(CASLAYOUT_SOURCE_DIR) + "/samples/featcodes/bedroom.json";
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{false, true, "", ""}, nullptr);
  REQUIRE(data.spec().feat_codes.size() > 1000);
  data::FeatCodeTable table = data::load_featcodes(cfg.featcodes_path);
  TrainBatch b = data.train_batch(1, 4);
  REQUIRE(b.nodes.feat_dim == 256);
  size_t checked = 0;
  for (int r = 0; r < b.size(); ++r)
    for (int s = 0; s < b.nodes.N; ++s) {
      const float* f = &b.nodes.feat[(static_cast<size_t>(r) * b.nodes.N + s) * 256];
      if (b.nodes.furniture_mask[r * b.nodes.N + s] == 0.f) {
        for (int q = 0; q < 256; ++q) REQUIRE(f[q] == 0.f);
        continue;
      }
      auto codes = data::codes_from_channels(f, 4, 64);
      // The slot holds one of the room's objects; its codes are that jid's.
      bool found = false;
      for (const auto& o : b.rooms[r].objects) {
        const data::FeatModel* m = table.find(o.jid);
        found |= m && m->codes == codes;
      }
      REQUIRE(found);
      int plus = 0;
      for (int q = 0; q < 256; ++q) plus += f[q] == 1.f;
      REQUIRE(plus == 4);
      ++checked;
    }
  REQUIRE(checked > 4);
}

TEST_CASE("feature codes: a table of another room type is refused", "[train][featcodes]") {
  data::BatchSpec spec;
  std::vector<data::Room> none[2];
  REQUIRE_THROWS_WITH(attach_feat_codes(std::string(CASLAYOUT_SOURCE_DIR) + "/samples/featcodes/livingroom.json",
                                        "bedroom", none, 2, spec, nullptr),
                      Catch::Contains("livingroom") && Catch::Contains("/room_type"));
}
