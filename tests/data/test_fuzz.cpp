// 1,000 damaged inputs (npz, room JSON, PNG): truncations, byte flips, forged
// size fields, inserted bytes. Every one must end in an InputError or a valid
// room; anything else (another exception type, a crash) fails the test. Run this
// binary under -DCASLAYOUT_SANITIZE=ON as well.
#include <catch2/catch.hpp>

#include <random>

#include "core/error.h"
#include "data/atiss_io.h"
#include "data/file_util.h"
#include "data/image_io.h"
#include "data/npz_io.h"
#include "data/room_json.h"
#include "data/room_loader.h"
#include "data/validate.h"
#include "tests/data/data_test_util.h"

using namespace caslayout;
using namespace caslayout::data;

namespace {

const std::string kRoomDir = "ssr3dfront/bedroom/1e4c1b89-895e-4663-9469-f2e837fb39fd_MasterBedroom-118594";

std::vector<uint8_t> mutate(std::vector<uint8_t> b, std::mt19937_64& rng) {
  auto pos = [&]() { return b.empty() ? size_t{0} : static_cast<size_t>(rng() % b.size()); };
  switch (rng() % 5) {
    case 0:  // truncation
      b.resize(pos());
      break;
    case 1:  // a few flipped bytes
      for (int k = 1 + static_cast<int>(rng() % 8); k > 0 && !b.empty(); --k) b[pos()] ^= static_cast<uint8_t>(1 + rng() % 255);
      break;
    case 2: {  // a forged 32-bit field (sizes, offsets, counts)
      if (b.size() < 4) break;
      size_t p = pos() % (b.size() - 3);
      uint32_t v = (rng() % 3 == 0) ? 0xffffffffu : (rng() % 2 ? static_cast<uint32_t>(rng()) : 0u);
      for (int k = 0; k < 4; ++k) b[p + k] = (v >> (8 * k)) & 0xff;
      break;
    }
    case 3: {  // inserted junk
      size_t p = pos();
      std::vector<uint8_t> junk(1 + rng() % 16);
      for (auto& c : junk) c = static_cast<uint8_t>(rng());
      b.insert(b.begin() + static_cast<long>(p), junk.begin(), junk.end());
      break;
    }
    default:  // a zeroed run
      for (size_t p = pos(), n = 1 + rng() % 64; n > 0 && p < b.size(); --n, ++p) b[p] = 0;
      break;
  }
  return b;
}

struct Tally {
  int errors = 0, valid = 0, invalid_rooms = 0;
};

template <typename F>
void expect_clean(F&& f, Tally& t) {
  try {
    if (f()) ++t.valid;
    else ++t.invalid_rooms;
  } catch (const InputError&) {
    ++t.errors;
  }
  // Any other exception propagates and fails the test case.
}

}  // namespace

TEST_CASE("1000 mutated npz, JSON and PNG inputs end in a clean error or a valid room", "[data][fuzz]") {
  std::mt19937_64 rng(20260613);
  std::vector<uint8_t> npz = read_binary_file(test::samples(kRoomDir + "/boxes.npz"));
  std::vector<uint8_t> png = read_binary_file(test::samples(kRoomDir + "/room_mask.png"));
  std::vector<Room> rooms = load_rooms(test::samples(kRoomDir));
  std::string json_text = rooms_to_document(rooms, "bedroom");
  // A stored (uncompressed) copy too, so flips reach the npy headers directly.
  NpzFile z = parse_npz(npz, "boxes.npz");
  std::vector<std::pair<std::string, NpyArray>> arrays;
  for (const auto& k : z.order) arrays.push_back({k, z.get(k)});
  std::vector<uint8_t> npz_stored = write_npz(arrays);

  AtissRoomOptions ao;
  ao.room_type = "bedroom";
  Tally t_npz, t_json, t_png;
  for (int i = 0; i < 1000; ++i) {
    int kind = i % 10;
    if (kind < 4) {
      std::vector<uint8_t> bytes = mutate(kind % 2 ? npz : npz_stored, rng);
      expect_clean(
          [&] {
            NpzFile f = parse_npz(bytes, "fuzz.npz");
            AtissRoomResult r = atiss_room_from_npz(f, "fuzz", ao);
            return room_errors(r.room).empty();
          },
          t_npz);
    } else if (kind < 7) {
      std::vector<uint8_t> b(json_text.begin(), json_text.end());
      b = mutate(b, rng);
      std::string text(b.begin(), b.end());
      expect_clean([&] { return !parse_rooms_text(text, "fuzz.json").empty(); }, t_json);
    } else {
      std::vector<uint8_t> bytes = mutate(png, rng);
      expect_clean(
          [&] {
            Image img = decode_png(bytes, "fuzz.png");
            return img.width > 0 && img.pixels.size() == size_t(img.width) * img.height * img.channels;
          },
          t_png);
    }
  }
  // The mix must exercise both outcomes, or the test proves nothing.
  CHECK(t_npz.errors > 50);
  CHECK(t_json.errors > 50);
  CHECK(t_png.errors > 50);
  CHECK(t_npz.valid + t_npz.invalid_rooms + t_json.valid + t_png.valid > 20);
  CHECK(t_npz.errors + t_npz.valid + t_npz.invalid_rooms + t_json.errors + t_json.valid + t_json.invalid_rooms +
            t_png.errors + t_png.valid + t_png.invalid_rooms ==
        1000);
}
