// npy / npz / zip readers: dtypes, 0-d arrays, stored and deflated members,
// and a clean InputError for every kind of damage.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <cstring>
#include <limits>

#include "core/error.h"
#include "data/file_util.h"
#include "data/npz_io.h"
#include "data/zip_archive.h"
#include "tests/data/data_test_util.h"
#include "tests/test_util.h"

using namespace caslayout;
using namespace caslayout::data;

namespace {
const std::string kRoom = "ssr3dfront/bedroom/1e4c1b89-895e-4663-9469-f2e837fb39fd_MasterBedroom-118594";

}  // namespace

TEST_CASE("npy round trip of every supported dtype, including 0-d and strings", "[data][npz]") {
  std::vector<std::pair<std::string, NpyArray>> arrays = {
      {"f4", make_npy_f4({2, 3}, {1, 2, 3, 4, 5, 6.5f})},
      {"f8", make_npy_f8({3}, {0.1, -2, 1e300})},
      {"i8", make_npy_i8({1, 3}, {-1, 0, int64_t{1} << 40})},
      {"u1", make_npy_u1({2, 2, 1}, {0, 255, 7, 9})},
      {"s0", make_npy_str({}, {"MasterBedroom-28057"})},
      {"s1", make_npy_str({2}, {"a", "\xc3\xa9t\xc3\xa9"})},
  };
  NpzFile z = parse_npz(write_npz(arrays), "mem.npz");
  REQUIRE(z.order == std::vector<std::string>{"f4", "f8", "i8", "u1", "s0", "s1"});
  CHECK(z.get("f4").shape == std::vector<int64_t>{2, 3});
  CHECK(z.get("f4").to_doubles()[5] == 6.5);
  CHECK(z.get("f8").to_doubles()[2] == 1e300);
  CHECK(z.get("i8").to_ints()[2] == (int64_t{1} << 40));
  CHECK(z.get("u1").to_ints() == std::vector<int64_t>{0, 255, 7, 9});
  CHECK(z.get("s0").shape.empty());
  CHECK(z.get("s0").shape_str() == "()");
  CHECK(z.get("s0").to_strings()[0] == "MasterBedroom-28057");
  CHECK(z.get("s1").to_strings()[1] == "\xc3\xa9t\xc3\xa9");  // UTF-32 -> UTF-8
  CHECK(z.get("s1").descr == "<U3");
}

TEST_CASE("a real savez_compressed archive (deflated members) reads", "[data][npz]") {
  NpzFile z = read_npz(test::samples(kRoom + "/boxes.npz"));
  CHECK(z.get("class_labels").shape == std::vector<int64_t>{static_cast<int64_t>(z.get("sizes").shape[0]), 23});
  CHECK(z.get("room_layout").descr == "|u1");
  CHECK(z.get("room_layout").shape == std::vector<int64_t>{256, 256, 1});
  CHECK(z.get("floor_plan_faces").descr == "<i8");
  CHECK(z.get("scene_uid").to_strings()[0] == kRoom.substr(kRoom.find_last_of('/') + 1));
}

TEST_CASE("damaged archives are clean InputErrors naming the file", "[data][npz]") {
  std::vector<uint8_t> good = read_binary_file(test::samples(kRoom + "/boxes.npz"));
  SECTION("not a zip") {
    std::vector<uint8_t> junk(200, 'x');
    CHECK_THAT(error_of([&] { parse_npz(junk, "x.npz"); }), Catch::Contains("x.npz") && Catch::Contains("not a zip"));
  }
  SECTION("empty file") { CHECK_THAT(error_of([&] { parse_npz({}, "e.npz"); }), Catch::Contains("not a zip")); }
  SECTION("every truncation") {
    for (size_t n : {size_t{10}, good.size() / 3, good.size() / 2, good.size() - 30, good.size() - 1}) {
      std::vector<uint8_t> cut(good.begin(), good.begin() + static_cast<long>(n));
      CHECK_THAT(error_of([&] { parse_npz(cut, "t.npz"); }), Catch::Contains("t.npz"));
    }
  }
  SECTION("a flipped byte inside deflated data fails the CRC or the inflater") {
    std::vector<uint8_t> bad = good;
    bad[200] ^= 0x55;
    CHECK_FALSE(error_of([&] { parse_npz(bad, "f.npz"); }).empty());
  }
  SECTION("an absurd declared size is refused before allocating") {
    // Central directory entry 0: uncompressed size at offset 24 of the record.
    ZipArchive zip(good, "g.npz");
    std::vector<uint8_t> bad = good;
    size_t eocd = bad.size() - 22;
    uint32_t cd = bad[eocd + 16] | (bad[eocd + 17] << 8) | (bad[eocd + 18] << 16) | (uint32_t(bad[eocd + 19]) << 24);
    bad[cd + 24] = bad[cd + 25] = bad[cd + 26] = 0xff, bad[cd + 27] = 0x7f;
    CHECK_THAT(error_of([&] { parse_npz(bad, "s.npz"); }), Catch::Contains("s.npz"));
  }
}

TEST_CASE("bad npy headers, dtypes and shapes", "[data][npz]") {
  NpyArray a = make_npy_f4({2, 2}, {1, 2, 3, 4});
  std::vector<uint8_t> bytes = write_npy(a);
  SECTION("data shorter than the shape") {
    bytes.resize(bytes.size() - 4);
    CHECK_THAT(error_of([&] { parse_npy(bytes, "a.npz", "x.npy"); }), Catch::Contains("x.npy") && Catch::Contains("size mismatch"));
  }
  SECTION("big-endian dtype") {
    std::string h(bytes.begin(), bytes.end());
    h.replace(h.find("<f4"), 3, ">f4");
    std::vector<uint8_t> b(h.begin(), h.end());
    CHECK_THAT(error_of([&] { parse_npy(b, "a.npz", "x.npy"); }), Catch::Contains("unsupported dtype"));
  }
  SECTION("Fortran order") {
    std::string h(bytes.begin(), bytes.end());
    h.replace(h.find("False"), 5, "True ");
    std::vector<uint8_t> b(h.begin(), h.end());
    CHECK_THAT(error_of([&] { parse_npy(b, "a.npz", "x.npy"); }), Catch::Contains("Fortran"));
  }
  SECTION("huge shape") {
    std::string h(bytes.begin(), bytes.end());
    h.replace(h.find("(2, 2)"), 6, "(9999999999999, 2)");
    std::vector<uint8_t> b(h.begin(), h.end());
    CHECK_THAT(error_of([&] { parse_npy(b, "a.npz", "x.npy"); }), Catch::Contains("x.npy"));
  }
  SECTION("missing key lists the keys present") {
    NpzFile z = parse_npz(write_npz({{"sizes", a}}), "k.npz");
    CHECK_THAT(error_of([&] { z.get("angles"); }), Catch::Contains("missing key \"angles\"") && Catch::Contains("sizes"));
  }
}
