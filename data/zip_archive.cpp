#include "data/zip_archive.h"

#include <zlib.h>

#include <algorithm>
#include <cstring>

#include "core/error.h"

namespace caslayout::data {

namespace {

constexpr uint32_t kEocdSig = 0x06054b50;
constexpr uint32_t kZip64EocdSig = 0x06064b50;
constexpr uint32_t kZip64LocatorSig = 0x07064b50;
constexpr uint32_t kCentralSig = 0x02014b50;
constexpr uint32_t kLocalSig = 0x04034b50;

// Little-endian reads that refuse to go past the end of the buffer.
struct Reader {
  const std::vector<uint8_t>& b;
  const std::string& file;
  bool has(uint64_t off, uint64_t n) const { return off <= b.size() && n <= b.size() - off; }
  void need(uint64_t off, uint64_t n, const char* what) const {
    if (!has(off, n))
      throw InputError(SourceLoc{file, 0, 0, what},
                       detail::cat("truncated zip archive: ", n, " bytes needed at offset ", off,
                                   ", file has ", b.size()));
  }
  uint16_t u16(uint64_t off) const { return static_cast<uint16_t>(b[off] | (b[off + 1] << 8)); }
  uint32_t u32(uint64_t off) const {
    return static_cast<uint32_t>(b[off]) | (static_cast<uint32_t>(b[off + 1]) << 8) |
           (static_cast<uint32_t>(b[off + 2]) << 16) | (static_cast<uint32_t>(b[off + 3]) << 24);
  }
  uint64_t u64(uint64_t off) const { return static_cast<uint64_t>(u32(off)) | (static_cast<uint64_t>(u32(off + 4)) << 32); }
};

void put16(std::vector<uint8_t>& o, uint16_t v) {
  o.push_back(v & 0xff);
  o.push_back(v >> 8);
}
void put32(std::vector<uint8_t>& o, uint32_t v) {
  for (int i = 0; i < 4; ++i) o.push_back((v >> (8 * i)) & 0xff);
}

}  // namespace

ZipArchive::ZipArchive(std::vector<uint8_t> bytes, std::string file)
    : bytes_(std::move(bytes)), file_(std::move(file)) {
  Reader r{bytes_, file_};
  if (bytes_.size() < 22) {
    if (bytes_.size() >= 4 && r.u32(0) == kLocalSig)
      throw InputError(SourceLoc{file_, 0, 0, ""}, "truncated zip archive (no end-of-central-directory record)");
    throw InputError(SourceLoc{file_, 0, 0, ""},
                     detail::cat("not a zip archive (.npz expected): only ", bytes_.size(), " bytes"));
  }
  // The EOCD record sits in the last 22 + (up to 65535 comment) bytes.
  uint64_t eocd = UINT64_MAX;
  uint64_t lowest = bytes_.size() > 22 + 65535 ? bytes_.size() - 22 - 65535 : 0;
  for (uint64_t off = bytes_.size() - 22 + 1; off-- > lowest;) {
    if (r.u32(off) == kEocdSig) {
      eocd = off;
      break;
    }
  }
  if (eocd == UINT64_MAX) {
    if (r.u32(0) == kLocalSig)
      throw InputError(SourceLoc{file_, 0, 0, ""},
                       "truncated or damaged zip archive: the end-of-central-directory record is missing");
    throw InputError(SourceLoc{file_, 0, 0, ""}, "not a zip archive (.npz expected): no zip signature found");
  }
  uint64_t n_entries = r.u16(eocd + 10);
  uint64_t cd_size = r.u32(eocd + 12);
  uint64_t cd_offset = r.u32(eocd + 16);
  // Zip64: the locator precedes the EOCD and points at the zip64 EOCD record.
  if ((n_entries == 0xffff || cd_size == 0xffffffff || cd_offset == 0xffffffff) && eocd >= 20 &&
      r.u32(eocd - 20) == kZip64LocatorSig) {
    uint64_t z64 = r.u64(eocd - 20 + 8);
    r.need(z64, 56, "zip64 end of central directory");
    if (r.u32(z64) != kZip64EocdSig)
      throw InputError(SourceLoc{file_, 0, 0, ""}, "damaged zip64 end-of-central-directory record");
    n_entries = r.u64(z64 + 32);
    cd_size = r.u64(z64 + 40);
    cd_offset = r.u64(z64 + 48);
  }
  r.need(cd_offset, cd_size, "central directory");
  // Each central record is at least 46 bytes: bound the count before reserving.
  if (n_entries > cd_size / 46)
    throw InputError(SourceLoc{file_, 0, 0, ""},
                     detail::cat("damaged zip archive: ", n_entries, " entries cannot fit in a ", cd_size,
                                 "-byte central directory"));
  members_.reserve(n_entries);
  uint64_t off = cd_offset;
  for (uint64_t i = 0; i < n_entries; ++i) {
    r.need(off, 46, "central directory entry");
    if (r.u32(off) != kCentralSig)
      throw InputError(SourceLoc{file_, 0, 0, ""},
                       detail::cat("damaged zip archive: bad central directory signature at entry ", i));
    ZipMember m;
    m.method = r.u16(off + 10);
    m.crc32 = r.u32(off + 16);
    m.compressed_size = r.u32(off + 20);
    m.size = r.u32(off + 24);
    uint64_t name_len = r.u16(off + 28), extra_len = r.u16(off + 30), comment_len = r.u16(off + 32);
    m.local_header_offset = r.u32(off + 42);
    r.need(off + 46, name_len + extra_len + comment_len, "central directory entry");
    m.name.assign(reinterpret_cast<const char*>(&bytes_[off + 46]), name_len);
    // Zip64 extended information: the 8-byte fields appear only for 0xffffffff values, in order.
    uint64_t ex = off + 46 + name_len, ex_end = ex + extra_len;
    while (ex + 4 <= ex_end) {
      uint16_t id = r.u16(ex), len = r.u16(ex + 2);
      if (ex + 4 + len > ex_end) break;
      if (id == 0x0001) {
        uint64_t p = ex + 4, pe = p + len;
        if (m.size == 0xffffffff && p + 8 <= pe) m.size = r.u64(p), p += 8;
        if (m.compressed_size == 0xffffffff && p + 8 <= pe) m.compressed_size = r.u64(p), p += 8;
        if (m.local_header_offset == 0xffffffff && p + 8 <= pe) m.local_header_offset = r.u64(p), p += 8;
      }
      ex += 4 + len;
    }
    members_.push_back(std::move(m));
    off += 46 + name_len + extra_len + comment_len;
  }
}

std::vector<uint8_t> ZipArchive::extract(const ZipMember& m, uint64_t max_size) const {
  Reader r{bytes_, file_};
  const std::string field = m.name;
  r.need(m.local_header_offset, 30, m.name.c_str());
  if (r.u32(m.local_header_offset) != kLocalSig)
    throw InputError(SourceLoc{file_, 0, 0, field}, "damaged zip archive: bad local header signature");
  uint64_t data = m.local_header_offset + 30 + r.u16(m.local_header_offset + 26) + r.u16(m.local_header_offset + 28);
  if (!r.has(data, m.compressed_size))
    throw InputError(SourceLoc{file_, 0, 0, field},
                     detail::cat("truncated zip member: ", m.compressed_size, " compressed bytes declared, ",
                                 data <= bytes_.size() ? bytes_.size() - data : 0, " present"));
  if (m.size > max_size)
    throw InputError(SourceLoc{file_, 0, 0, field},
                     detail::cat("zip member declares ", m.size, " bytes, more than the limit of ", max_size));
  std::vector<uint8_t> out;
  if (m.method == 0) {
    if (m.compressed_size != m.size)
      throw InputError(SourceLoc{file_, 0, 0, field}, "damaged zip member: stored sizes disagree");
    out.assign(bytes_.begin() + static_cast<long>(data), bytes_.begin() + static_cast<long>(data + m.size));
  } else if (m.method == 8) {
    // Deflate cannot expand beyond ~1032:1; a larger claim is corruption.
    if (m.size > m.compressed_size * 1032 + 64)
      throw InputError(SourceLoc{file_, 0, 0, field},
                       detail::cat("damaged zip member: ", m.size, " bytes cannot come from ",
                                   m.compressed_size, " deflated bytes"));
    out.resize(m.size);
    z_stream zs;
    std::memset(&zs, 0, sizeof zs);
    if (inflateInit2(&zs, -MAX_WBITS) != Z_OK) throw InternalError("zlib inflateInit2 failed");
    zs.next_in = const_cast<Bytef*>(&bytes_[data]);
    zs.avail_in = static_cast<uInt>(std::min<uint64_t>(m.compressed_size, UINT32_MAX));
    zs.next_out = out.data();
    zs.avail_out = static_cast<uInt>(out.size());
    int rc = inflate(&zs, Z_FINISH);
    uint64_t produced = zs.total_out;
    const char* zmsg = zs.msg;
    std::string zerr = zmsg ? zmsg : "";
    inflateEnd(&zs);
    if (rc != Z_STREAM_END || produced != m.size)
      throw InputError(SourceLoc{file_, 0, 0, field},
                       rc == Z_DATA_ERROR ? "corrupt deflate data: " + zerr
                                          : detail::cat("deflate stream ended after ", produced, " of ", m.size,
                                                        " bytes (truncated or damaged)"));
  } else {
    throw InputError(SourceLoc{file_, 0, 0, field},
                     detail::cat("unsupported zip compression method ", m.method, " (expected 0 stored or 8 deflate)"));
  }
  uint32_t crc = static_cast<uint32_t>(::crc32(0L, out.data(), static_cast<uInt>(out.size())));
  if (crc != m.crc32)
    throw InputError(SourceLoc{file_, 0, 0, field}, "damaged zip member: CRC-32 mismatch");
  return out;
}

std::vector<uint8_t> make_zip_stored(const std::vector<std::pair<std::string, std::vector<uint8_t>>>& members) {
  std::vector<uint8_t> out, cd;
  for (const auto& [name, data] : members) {
    CL_CHECK(data.size() < 0xffffffffu && name.size() < 0xffff, "member too large for a plain zip");
    uint32_t crc = static_cast<uint32_t>(::crc32(0L, data.data(), static_cast<uInt>(data.size())));
    uint32_t offset = static_cast<uint32_t>(out.size());
    put32(out, kLocalSig);
    put16(out, 20), put16(out, 0), put16(out, 0), put16(out, 0), put16(out, 0x21);
    put32(out, crc), put32(out, static_cast<uint32_t>(data.size())), put32(out, static_cast<uint32_t>(data.size()));
    put16(out, static_cast<uint16_t>(name.size())), put16(out, 0);
    out.insert(out.end(), name.begin(), name.end());
    out.insert(out.end(), data.begin(), data.end());
    put32(cd, kCentralSig);
    put16(cd, 20), put16(cd, 20), put16(cd, 0), put16(cd, 0), put16(cd, 0), put16(cd, 0x21);
    put32(cd, crc), put32(cd, static_cast<uint32_t>(data.size())), put32(cd, static_cast<uint32_t>(data.size()));
    put16(cd, static_cast<uint16_t>(name.size())), put16(cd, 0), put16(cd, 0), put16(cd, 0), put16(cd, 0);
    put32(cd, 0), put32(cd, offset);
    cd.insert(cd.end(), name.begin(), name.end());
  }
  uint32_t cd_offset = static_cast<uint32_t>(out.size());
  out.insert(out.end(), cd.begin(), cd.end());
  put32(out, kEocdSig);
  put16(out, 0), put16(out, 0);
  put16(out, static_cast<uint16_t>(members.size())), put16(out, static_cast<uint16_t>(members.size()));
  put32(out, static_cast<uint32_t>(cd.size())), put32(out, cd_offset);
  put16(out, 0);
  return out;
}

}  // namespace caslayout::data
