#include "data/npz_write.h"

#include <zlib.h>

#include "core/error.h"

namespace caslayout::data {

namespace {

void put16(std::vector<uint8_t>& o, uint32_t v) {
  o.push_back(static_cast<uint8_t>(v)), o.push_back(static_cast<uint8_t>(v >> 8));
}
void put32(std::vector<uint8_t>& o, uint32_t v) { put16(o, v & 0xffff), put16(o, v >> 16); }

// Raw deflate (no zlib header), the form zip method 8 stores.
std::vector<uint8_t> deflate_raw(const std::vector<uint8_t>& in, int level) {
  z_stream zs{};
  CL_CHECK(deflateInit2(&zs, level, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY) == Z_OK, "deflateInit2");
  std::vector<uint8_t> out(deflateBound(&zs, static_cast<uLong>(in.size())));
  zs.next_in = const_cast<Bytef*>(in.data());
  zs.avail_in = static_cast<uInt>(in.size());
  zs.next_out = out.data();
  zs.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&zs, Z_FINISH);
  const size_t n = zs.total_out;
  deflateEnd(&zs);
  CL_CHECK(rc == Z_STREAM_END, "deflate did not finish within deflateBound");
  out.resize(n);
  return out;
}

constexpr uint32_t kLocalSig = 0x04034b50, kCentralSig = 0x02014b50, kEocdSig = 0x06054b50;
constexpr uint32_t kDosDate = 0x21;  // 1980-01-01, the zip epoch: archives are byte-reproducible

}  // namespace

std::vector<uint8_t> write_npz_compressed(const std::vector<std::pair<std::string, NpyArray>>& arrays, int level) {
  CL_CHECK(level >= 1 && level <= 9, "deflate level ", level);
  CL_CHECK(arrays.size() < 0xffff, "too many npz members for a plain zip");
  std::vector<uint8_t> out, cd;
  for (const auto& [key, a] : arrays) {
    const std::string name = key + ".npy";
    const std::vector<uint8_t> raw = write_npy(a);
    CL_CHECK(raw.size() < 0xffffffffu && name.size() < 0xffff, "member too large for a plain zip: ", name);
    const uint32_t crc = static_cast<uint32_t>(::crc32(0L, raw.data(), static_cast<uInt>(raw.size())));
    const std::vector<uint8_t> z = deflate_raw(raw, level);
    const uint32_t offset = static_cast<uint32_t>(out.size());
    auto header = [&](std::vector<uint8_t>& o, bool central) {
      put32(o, central ? kCentralSig : kLocalSig);
      if (central) put16(o, 20);                        // version made by
      put16(o, 20), put16(o, 0), put16(o, 8);           // version needed, flags, method deflate
      put16(o, 0), put16(o, kDosDate);                  // time, date
      put32(o, crc), put32(o, static_cast<uint32_t>(z.size())), put32(o, static_cast<uint32_t>(raw.size()));
      put16(o, static_cast<uint32_t>(name.size())), put16(o, 0);  // name length, extra length
      if (central) put16(o, 0), put16(o, 0), put16(o, 0), put32(o, 0), put32(o, offset);
      o.insert(o.end(), name.begin(), name.end());
    };
    header(out, false);
    out.insert(out.end(), z.begin(), z.end());
    header(cd, true);
  }
  const uint32_t cd_offset = static_cast<uint32_t>(out.size());
  out.insert(out.end(), cd.begin(), cd.end());
  put32(out, kEocdSig);
  put16(out, 0), put16(out, 0);
  put16(out, static_cast<uint32_t>(arrays.size())), put16(out, static_cast<uint32_t>(arrays.size()));
  put32(out, static_cast<uint32_t>(cd.size())), put32(out, cd_offset);
  put16(out, 0);
  return out;
}

}  // namespace caslayout::data
