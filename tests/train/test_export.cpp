// Half-precision checkpoints (CheckpointWriter::set_half) and `train export`
// (train/export_models.h): values round to the nearest half, the reader
// converts back, out-of-range values are refused, unfinished runs are not shipped.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <random>

#include "core/checkpoint_io.h"
#include "core/error.h"
#include "train/export_models.h"
#include "train_test_util.h"

using namespace caslayout;

TEST_CASE("checkpoint: half storage rounds to the nearest half and reads back as f32", "[train][export]") {
  const std::string dir = train::testing::scratch_dir("half");
  Tensor t({4, 8});
  std::mt19937 rng(3);
  std::normal_distribution<float> nd(0.f, 2.f);
  for (int64_t i = 0; i < t.numel(); ++i) t.data()[i] = nd(rng);
  // Exact halves, a subnormal half, zero, the largest half and a rounding tie.
  const float special[] = {1.f, -0.5f, 6.1035156e-05f, 5.9604645e-08f, 0.f, 65504.f, 1.f + 1.f / 2048.f, -3.f};
  for (int i = 0; i < 8; ++i) t.data()[i] = special[i];
  CheckpointWriter w;
  w.meta()["x"] = 1;
  w.add("t", t);
  w.set_half(true);
  w.write(dir + "/h.ckpt");
  CheckpointReader r(dir + "/h.ckpt");
  REQUIRE(r.entries()[0].half);
  REQUIRE(std::filesystem::file_size(dir + "/h.ckpt") < static_cast<uintmax_t>(64 + 512 + t.numel() * 3));
  Tensor b = r.read("t");
  for (int i = 0; i < 6; ++i) REQUIRE(b.data()[i] == special[i]);
  REQUIRE(b.data()[6] == 1.f);  // tie: to even
  REQUIRE(b.data()[7] == -3.f);
  for (int64_t i = 8; i < t.numel(); ++i) {
    const float a = t.data()[i], h = b.data()[i];
    REQUIRE(std::fabs(a - h) <= std::ldexp(1.0, std::ilogb(a) - 11) * 1.0001);
  }
  // Beyond the half range: refused, naming the tensor.
  Tensor big({1});
  big.data()[0] = 1e6f;
  CheckpointWriter w2;
  w2.add("big", big);
  w2.set_half(true);
  REQUIRE_THROWS_WITH(w2.write(dir + "/big.ckpt"), Catch::Contains("big") && Catch::Contains("half range"));
  REQUIRE_FALSE(std::filesystem::exists(dir + "/big.ckpt"));
}

TEST_CASE("train export: finished inference files only, headers kept", "[train][export]") {
  const std::string dir = train::testing::scratch_dir("export");
  REQUIRE_THROWS_AS(train::export_model_set(dir, dir + "/out", true), InputError);
  Tensor t({3});
  for (int i = 0; i < 3; ++i) t.data()[i] = 0.25f * i;
  auto write = [&](const std::string& task, bool completed) {
    std::filesystem::create_directories(dir + "/run/" + task);
    CheckpointWriter w;
    w.meta() = {{"format", "caslayout-train-checkpoint"}, {"task", task}, {"completed", completed}, {"step", 7}};
    w.add("model.denoiser.w", t);
    w.write(dir + "/run/" + task + "/model.ckpt");
  };
  write("type", true);
  write("property", true);
  auto files = train::export_model_set(dir + "/run", dir + "/out", true);
  REQUIRE(files.size() == 2);
  CheckpointReader r(dir + "/out/type/model.ckpt");
  REQUIRE(r.meta()["step"] == 7);
  REQUIRE(r.meta()["storage"] == "f16");
  REQUIRE(r.read("model.denoiser.w").data()[2] == 0.5f);
  REQUIRE(files[0].max_abs_error == 0.0);  // quarters are exact halves
  // A vae run is shipped on its own (the no-co-training ablation), not next to cotrain.
  write("vae", true);
  REQUIRE(train::export_model_set(dir + "/run", dir + "/out_vae", true).size() == 3);
  write("cotrain", true);
  files = train::export_model_set(dir + "/run", dir + "/out_co", true);
  REQUIRE(files.size() == 3);
  for (const auto& f : files) REQUIRE(f.task != "vae");
  REQUIRE_FALSE(std::filesystem::exists(dir + "/out_co/vae"));
  write("cotrain", false);
  REQUIRE_THROWS_WITH(train::export_model_set(dir + "/run", dir + "/out2", true), Catch::Contains("did not finish"));
}
