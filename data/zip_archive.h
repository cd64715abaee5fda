#pragma once
// A minimal, defensive reader (and stored-only writer) for zip archives, enough
// for numpy .npz files: members stored (method 0) or deflated (method 8),
// optional zip64 extra fields. Every offset and size read from the file is
// bounds-checked before use and no buffer is sized from an unchecked field, so a
// truncated or corrupted archive ends in an InputError, never a crash.
#include <cstdint>
#include <string>
#include <vector>

namespace caslayout::data {

struct ZipMember {
  std::string name;
  uint16_t method = 0;         // 0 stored, 8 deflate
  uint32_t crc32 = 0;
  uint64_t compressed_size = 0;
  uint64_t size = 0;           // uncompressed
  uint64_t local_header_offset = 0;
};

class ZipArchive {
 public:
  // Parses the end-of-central-directory record and the central directory.
  // `file` names the archive in errors. Throws InputError if it is not a zip.
  ZipArchive(std::vector<uint8_t> bytes, std::string file);

  const std::vector<ZipMember>& members() const { return members_; }
  const std::string& file() const { return file_; }

  // Decompresses one member and checks its CRC-32. Members larger than
  // max_size (uncompressed) are refused before any allocation.
  std::vector<uint8_t> extract(const ZipMember& m, uint64_t max_size = (1ull << 28)) const;

 private:
  std::vector<uint8_t> bytes_;
  std::string file_;
  std::vector<ZipMember> members_;
};

// Builds a zip archive of stored members (what np.savez writes). Used to write
// test fixtures and exports; the reader handles both stored and deflated.
std::vector<uint8_t> make_zip_stored(const std::vector<std::pair<std::string, std::vector<uint8_t>>>& members);

}  // namespace caslayout::data
