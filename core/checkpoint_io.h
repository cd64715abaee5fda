#pragma once
// The tensor archive behind every checkpoint (STYLE B5): named float32 tensors
// plus a JSON header carrying whatever the caller needs to rebuild its objects
// from the file alone (model config, stage, optimizer step, RNG state, ...).
//
// File layout, version 1 (all integers little-endian):
//   bytes 0..3   magic "CLCK"
//   bytes 4..7   u32 format version
//   bytes 8..15  u64 length L of the JSON header
//   L bytes      JSON: {"meta": {...}, "data_bytes": D,
//                       "tensors": [{"name", "shape", "offset", "crc32c"}, ...]}
//   zero padding to a multiple of 64 bytes
//   D bytes      raw little-endian f32 data; "offset" is relative to its start.
//                A tensor entry with "dtype": "f16" holds IEEE half floats
//                instead (CheckpointWriter::set_half: inference files half the
//                size); readers convert back to f32, absent "dtype" means f32.
//
// Requires: names are unique; each tensor has 0..4 dims.
// Ensures: write() is atomic (FILE.tmp, fsync, rename), so a crash leaves either
//   the old file or the new one. Opening a file validates the magic, the
//   version, the JSON and every tensor's extent against the file length before
//   any tensor memory is allocated; reading a tensor verifies its checksum. Any
//   failure is an InputError naming the file and, where one is involved, the
//   tensor — never a crash or an allocation sized by untrusted bytes.
#include <cstdint>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/rng.h"
#include "core/shape.h"
#include "core/tensor.h"

namespace caslayout {

constexpr uint32_t kCheckpointVersion = 1;

// Collects named tensors (handles, so views into flat buffers cost nothing) and
// the JSON metadata, then writes them in one go.
class CheckpointWriter {
 public:
  nlohmann::json& meta() { return meta_; }
  // The tensor's current contents are written at write() time.
  void add(const std::string& name, const Tensor& t);
  bool contains(const std::string& name) const;
  // Store every tensor as IEEE half (round to nearest even; values beyond
  // ±65504 become ±inf, which the writer refuses). For inference files only:
  // training state must stay f32 to resume bit-exactly.
  void set_half(bool on) { half_ = on; }
  // Writes `path` atomically. IO failures are InputErrors naming the path.
  void write(const std::string& path) const;

 private:
  nlohmann::json meta_ = nlohmann::json::object();
  std::vector<std::pair<std::string, Tensor>> tensors_;
  bool half_ = false;
};

struct CheckpointEntry {
  std::string name;
  Shape shape;
  uint64_t offset = 0;  // bytes from the start of the data section
  uint32_t crc32c = 0;  // of the stored bytes
  bool half = false;    // stored as IEEE half
};

// What a loader expects to find: a name and the shape its model needs.
struct ExpectedTensor {
  std::string name;
  Shape shape;
};

class CheckpointReader {
 public:
  // Opens and validates `path` (see Ensures above); reads no tensor data.
  explicit CheckpointReader(const std::string& path);
  ~CheckpointReader();
  CheckpointReader(const CheckpointReader&) = delete;
  CheckpointReader& operator=(const CheckpointReader&) = delete;

  const std::string& path() const { return path_; }
  uint32_t version() const { return version_; }
  const nlohmann::json& meta() const { return meta_; }
  const std::vector<CheckpointEntry>& entries() const { return entries_; }
  const CheckpointEntry* find(const std::string& name) const;  // nullptr if absent

  // Throws one InputError listing every expected tensor that is missing or has
  // another shape, and every tensor under `prefix` that nobody expects.
  // Names in `expected` are full names (prefix included).
  void check_matches(const std::vector<ExpectedTensor>& expected, const std::string& prefix) const;

  // Reads tensor `name` into `dst` (same shape required; InputError otherwise),
  // verifying its checksum.
  void read_into(const std::string& name, Tensor& dst) const;
  // Reads tensor `name` into a new tensor of its stored shape.
  Tensor read(const std::string& name) const;

 private:
  void read_entry(const CheckpointEntry& e, float* dst) const;
  std::string path_;
  FILE* file_ = nullptr;
  uint32_t version_ = 0;
  uint64_t data_start_ = 0;
  uint64_t data_bytes_ = 0;
  nlohmann::json meta_;
  std::vector<CheckpointEntry> entries_;
};

// Rng state as JSON (5 unsigned 64-bit words) and back; a malformed value is an
// InputError naming `file` and `field`.
nlohmann::json rng_state_to_json(const Rng& rng);
void rng_state_from_json(Rng& rng, const nlohmann::json& j, const std::string& file,
                         const std::string& field);

// CRC-32C (Castagnoli) of n bytes, continuing from `crc` (0 to start).
uint32_t crc32c(const void* data, size_t n, uint32_t crc = 0);

}  // namespace caslayout
