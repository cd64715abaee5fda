// The checkpoint archive: exact round trip, atomic write, and a clear
// InputError naming the file (and the tensor, where one is involved) for every
// kind of damage — truncation at any point, wrong magic, a future version, a
// corrupted header or data byte, hostile sizes — never a crash or a huge
// allocation.
#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/allocator.h"
#include "core/checkpoint_io.h"
#include "core/error.h"
#include "core/grad_check.h"

using namespace caslayout;
namespace fs = std::filesystem;

namespace {

std::string tmp_path(const std::string& name) {
  fs::path dir = fs::path(CASLAYOUT_BINARY_DIR) / "test_tmp" / "checkpoint_io";
  fs::create_directories(dir);
  return (dir / name).string();
}

std::vector<char> slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<char>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

void spit(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Writes a small archive: "a" [2, 3], "b.weight" [4], "c" [0], "d" [] (scalar).
std::string write_sample(const std::string& name, Tensor* a_out = nullptr) {
  Rng rng(7);
  Tensor a = random_tensor({2, 3}, rng), b = random_tensor({4}, rng);
  Tensor c(Shape{0}), d = Tensor::full(Shape{}, 42.f);
  CheckpointWriter w;
  w.meta()["config"] = {{"dim", 3}, {"name", "sample"}};
  w.meta()["rng"] = rng_state_to_json(rng);
  w.add("a", a);
  w.add("b.weight", b);
  w.add("c", c);
  w.add("d", d);
  const std::string path = tmp_path(name);
  w.write(path);
  if (a_out) *a_out = a;
  return path;
}

// The InputError message of `fn`, or "" if it did not throw one.
template <typename F>
std::string input_error(F&& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("checkpoint archive round-trips tensors and metadata exactly", "[checkpoint]") {
  Tensor a;
  const std::string path = write_sample("roundtrip.clck", &a);
  REQUIRE_FALSE(fs::exists(path + ".tmp"));
  CheckpointReader r(path);
  CHECK(r.version() == kCheckpointVersion);
  CHECK(r.meta()["config"]["dim"] == 3);
  CHECK(r.entries().size() == 4);
  Tensor back = r.read("a");
  REQUIRE(back.shape() == Shape({2, 3}));
  for (int64_t i = 0; i < a.numel(); ++i) CHECK(back[i] == a[i]);  // bit-exact
  CHECK(r.read("c").numel() == 0);
  CHECK(r.read("d").shape() == Shape{});
  CHECK(r.read("d")[0] == 42.f);
  Tensor dst(Shape{4});
  r.read_into("b.weight", dst);
  // RNG state survives: the restored generator continues the same stream.
  Rng orig(7);
  random_tensor({2, 3}, orig);
  random_tensor({4}, orig);
  Rng restored(1);
  rng_state_from_json(restored, r.meta()["rng"], path, "/meta/rng");
  for (int i = 0; i < 5; ++i) CHECK(restored.next_u64() == orig.next_u64());
}

TEST_CASE("checkpoint mismatches are reported all at once, naming file and tensors", "[checkpoint]") {
  const std::string path = write_sample("mismatch.clck");
  CheckpointReader r(path);
  // Expect: a with another shape, b.weight fine, e missing; c and d unexpected.
  const std::string msg = input_error([&] {
    r.check_matches({{"a", Shape{3, 2}}, {"b.weight", Shape{4}}, {"e", Shape{5}}}, "");
  });
  INFO(msg);
  CHECK(msg.find(path) != std::string::npos);
  CHECK(msg.find("4 problems") != std::string::npos);
  CHECK(msg.find("missing (1):\n    e [5]") != std::string::npos);
  CHECK(msg.find("a is [2, 3] in the file, the model expects [3, 2]") != std::string::npos);
  CHECK(msg.find("unexpected (2):") != std::string::npos);
  CHECK(msg.find("c [0]") != std::string::npos);
  // A prefix limits what counts as unexpected.
  CHECK_NOTHROW(r.check_matches({{"b.weight", Shape{4}}}, "b."));
  // read_into a wrongly shaped destination names the tensor.
  Tensor wrong(Shape{5});
  const std::string m2 = input_error([&] { r.read_into("b.weight", wrong); });
  CHECK(m2.find("b.weight") != std::string::npos);
  CHECK(m2.find(path) != std::string::npos);
}

TEST_CASE("a truncated checkpoint is a clear error at every cut point", "[checkpoint]") {
  const std::string path = write_sample("full.clck");
  const std::vector<char> bytes = slurp(path);
  const std::string cut = tmp_path("cut.clck");
  bool named_tensor = false;
  for (size_t n = 0; n < bytes.size(); ++n) {
    spit(cut, std::vector<char>(bytes.begin(), bytes.begin() + static_cast<long>(n)));
    const std::string msg = input_error([&] { CheckpointReader r(cut); });
    INFO("cut at " << n << " of " << bytes.size() << ": " << msg);
    REQUIRE(!msg.empty());
    CHECK(msg.find(cut) != std::string::npos);
    if (msg.find("truncated") != std::string::npos && msg.find("tensor '") != std::string::npos)
      named_tensor = true;
  }
  CHECK(named_tensor);
  // Cutting inside the last tensor's data names that tensor.
  spit(cut, std::vector<char>(bytes.begin(), bytes.end() - 2));
  const std::string msg = input_error([&] { CheckpointReader r(cut); });
  CHECK(msg.find("tensor 'd'") != std::string::npos);
  // Extra bytes are corruption too.
  std::vector<char> longer = bytes;
  longer.push_back('x');
  spit(cut, longer);
  CHECK(input_error([&] { CheckpointReader r(cut); }).find("unexpected bytes") != std::string::npos);
}

TEST_CASE("wrong magic, future version and corrupted bytes are clear errors", "[checkpoint]") {
  const std::string path = write_sample("base.clck");
  const std::vector<char> bytes = slurp(path);
  const std::string bad = tmp_path("bad.clck");

  std::vector<char> b = bytes;
  b[0] = 'P';
  b[1] = 'K';
  spit(bad, b);
  std::string msg = input_error([&] { CheckpointReader r(bad); });
  CHECK(msg.find(bad) != std::string::npos);
  CHECK(msg.find("magic 'PKCK', expected 'CLCK'") != std::string::npos);

  b = bytes;
  b[4] = 9;  // version 9
  spit(bad, b);
  msg = input_error([&] { CheckpointReader r(bad); });
  CHECK(msg.find("format version 9, this build reads 1..1") != std::string::npos);

  // A flipped bit in a tensor's data: the checksum names the tensor on read.
  b = bytes;
  b[b.size() - 20] ^= 0x10;  // inside "b.weight" (the last 4 bytes are "d", before them "b.weight" ends)
  spit(bad, b);
  {
    CheckpointReader r(bad);  // the header is intact
    std::string which;
    for (const char* name : {"a", "b.weight", "d"}) {
      const std::string m = input_error([&] { r.read(name); });
      if (!m.empty()) which += name;
      if (!m.empty()) CHECK(m.find("corrupted (checksum") != std::string::npos);
    }
    CHECK(which == "b.weight");
  }

  // Garbage inside the JSON header.
  b = bytes;
  b[20] = '\x01';
  spit(bad, b);
  msg = input_error([&] { CheckpointReader r(bad); });
  CHECK(msg.find("JSON header is corrupted") != std::string::npos);

  // A header length far beyond the file is refused before allocating.
  b = bytes;
  for (int i = 8; i < 16; ++i) b[static_cast<size_t>(i)] = '\x7f';
  spit(bad, b);
  msg = input_error([&] { CheckpointReader r(bad); });
  CHECK(msg.find("does not fit") != std::string::npos);

  // Missing file.
  msg = input_error([&] { CheckpointReader r(tmp_path("no_such_file.clck")); });
  CHECK(msg.find("cannot open checkpoint") != std::string::npos);
}

TEST_CASE("hostile tensor sizes in a well-formed header allocate nothing", "[checkpoint]") {
  // Hand-written archive whose index claims a [2^40, 2^40, 2^40, 2^40] tensor
  // (and a second that overlaps the first): refused from the header alone.
  auto make = [](const std::string& json_text, uint64_t data_bytes) {
    std::string f("CLCK\x01\x00\x00\x00", 8);
    const uint64_t len = json_text.size();
    for (int i = 0; i < 8; ++i) f.push_back(static_cast<char>((len >> (8 * i)) & 0xff));
    f += json_text;
    while (f.size() % 64) f.push_back('\0');
    f.append(static_cast<size_t>(data_bytes), '\0');
    return std::vector<char>(f.begin(), f.end());
  };
  const std::string bad = tmp_path("hostile.clck");
  const uint64_t before = pool_stats().fresh_bytes;
  const std::string dim = std::to_string(uint64_t{1} << 40);
  spit(bad, make(R"({"meta":{},"data_bytes":16,"tensors":[{"name":"huge","shape":[)" + dim + "," + dim + "," + dim +
                     "," + dim + R"(],"offset":0,"crc32c":0}]})",
                 16));
  std::string msg = input_error([&] { CheckpointReader r(bad); });
  CHECK(msg.find("tensor 'huge'") != std::string::npos);
  CHECK(msg.find("larger than the 16-byte data section") != std::string::npos);

  spit(bad, make(R"({"meta":{},"data_bytes":16,"tensors":[{"name":"x","shape":[3],"offset":0,"crc32c":0},)"
                 R"({"name":"y","shape":[2],"offset":8,"crc32c":0}]})",
                 16));
  msg = input_error([&] { CheckpointReader r(bad); });
  CHECK(msg.find("overlaps") != std::string::npos);

  spit(bad, make(R"({"meta":{},"data_bytes":8,"tensors":[{"name":"x","shape":[1,2,3,4,5],"offset":0,"crc32c":0}]})", 8));
  msg = input_error([&] { CheckpointReader r(bad); });
  CHECK(msg.find("at most 4 dims") != std::string::npos);
  CHECK(pool_stats().fresh_bytes - before < (1u << 20));
}

TEST_CASE("crc32c matches the published check value", "[checkpoint]") {
  // CRC-32C("123456789") = 0xE3069283 (RFC 3720 check value).
  CHECK(crc32c("123456789", 9) == 0xE3069283u);
  // Continuing a CRC over two parts equals one pass.
  CHECK(crc32c("6789", 4, crc32c("12345", 5)) == 0xE3069283u);
}
