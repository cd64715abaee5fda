#include "core/checkpoint_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>
#include <vector>
#if defined(__SSE4_2__)
#include <nmmintrin.h>
#endif

#include "core/error.h"

namespace caslayout {

namespace {

using nlohmann::json;

constexpr char kMagic[4] = {'C', 'L', 'C', 'K'};
constexpr uint64_t kPreambleBytes = 16;  // magic + version + header length
constexpr uint64_t kAlign = 64;          // the data section starts on a 64-byte boundary
constexpr uint64_t kMaxDim = uint64_t{1} << 40;

uint64_t align_up(uint64_t n) { return (n + kAlign - 1) / kAlign * kAlign; }

void require_little_endian() {
  const uint32_t one = 1;
  unsigned char b;
  std::memcpy(&b, &one, 1);
  CL_CHECK(b == 1, "checkpoint_io: raw little-endian data needs a little-endian host");
}

void put_u32(unsigned char* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<unsigned char>(v >> (8 * i));
}
void put_u64(unsigned char* p, uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<unsigned char>(v >> (8 * i));
}
uint32_t get_u32(const unsigned char* p) {
  uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
uint64_t get_u64(const unsigned char* p) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

[[noreturn]] void fail(const std::string& path, const std::string& field, const std::string& what) {
  throw InputError(SourceLoc{path, 0, 0, field}, what);
}

std::string errno_text() { return std::strerror(errno); }

// Stored bytes of a tensor with `shape`; shapes reaching this point come from our
// own Shape type, so the product cannot overflow for any tensor that exists.
uint64_t stored_bytes(const Shape& s, bool half) { return static_cast<uint64_t>(s.numel()) * (half ? 2 : 4); }

// IEEE binary16 <-> binary32, round to nearest even (subnormals kept).
uint16_t to_half(float f) {
  uint32_t x;
  std::memcpy(&x, &f, 4);
  const uint32_t sign = (x >> 16) & 0x8000u;
  const uint32_t ax = x & 0x7fffffffu;
  if (ax >= 0x7f800000u) return static_cast<uint16_t>(sign | 0x7c00u | (ax > 0x7f800000u ? 0x200u : 0));
  if (ax >= 0x477ff000u) return static_cast<uint16_t>(sign | 0x7c00u);  // rounds beyond 65504
  if (ax < 0x38800000u) {  // below the smallest normal half: a subnormal (or 0)
    if (ax < 0x33000000u) return static_cast<uint16_t>(sign);
    const uint32_t mant = (ax & 0x7fffffu) | 0x800000u;
    const int shift = 126 - static_cast<int>(ax >> 23);  // 14..24
    uint32_t h = mant >> shift;
    const uint32_t rem = mant & ((1u << shift) - 1), half = 1u << (shift - 1);
    if (rem > half || (rem == half && (h & 1))) ++h;
    return static_cast<uint16_t>(sign | h);
  }
  uint32_t h = ((ax - 0x38000000u) >> 13);
  const uint32_t rem = ax & 0x1fffu;
  if (rem > 0x1000u || (rem == 0x1000u && (h & 1))) ++h;
  return static_cast<uint16_t>(sign | h);
}

float from_half(uint16_t h) {
  const uint32_t sign = (h & 0x8000u) << 16;
  uint32_t exp = (h >> 10) & 0x1f, mant = h & 0x3ffu, x;
  if (exp == 0x1f) {
    x = sign | 0x7f800000u | (mant << 13);
  } else if (exp == 0) {
    if (mant == 0) {
      x = sign;
    } else {  // subnormal: normalise
      int e = -1;
      do {
        ++e;
        mant <<= 1;
      } while (!(mant & 0x400u));
      x = sign | ((112 - e) << 23) | ((mant & 0x3ffu) << 13);
    }
  } else {
    x = sign | ((exp + 112) << 23) | (mant << 13);
  }
  float f;
  std::memcpy(&f, &x, 4);
  return f;
}

std::string shape_text(const Shape& s) { return s.str(); }

// Printable form of 4 magic bytes: the characters if printable, hex otherwise.
std::string magic_text(const unsigned char* m) {
  bool printable = true;
  for (int i = 0; i < 4; ++i) printable = printable && m[i] >= 0x20 && m[i] < 0x7f;
  std::ostringstream os;
  if (printable) {
    os << '\'' << std::string(reinterpret_cast<const char*>(m), 4) << '\'';
  } else {
    os << "0x" << std::hex;
    for (int i = 0; i < 4; ++i) os << (m[i] < 16 ? "0" : "") << static_cast<int>(m[i]);
  }
  return os.str();
}

uint32_t crc32c_table(uint32_t crc, const unsigned char* p, size_t n) {
  static const auto table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  for (size_t i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xff] ^ (crc >> 8);
  return crc;
}

}  // namespace

uint32_t crc32c(const void* data, size_t n, uint32_t crc) {
  const auto* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
#if defined(__SSE4_2__)
  // The CRC32 instruction computes exactly this polynomial, ~8 bytes per cycle.
  uint64_t c = crc;
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    uint64_t w;
    std::memcpy(&w, p + i, 8);
    c = _mm_crc32_u64(c, w);
  }
  crc = crc32c_table(static_cast<uint32_t>(c), p + i, n - i);
#else
  crc = crc32c_table(crc, p, n);
#endif
  return ~crc;
}

// ---------------------------------------------------------------- writer

void CheckpointWriter::add(const std::string& name, const Tensor& t) {
  CL_CHECK(!name.empty(), "CheckpointWriter: empty tensor name");
  CL_CHECK(t.defined(), "CheckpointWriter: tensor '", name, "' is undefined");
  CL_CHECK(!contains(name), "CheckpointWriter: tensor '", name, "' added twice");
  tensors_.emplace_back(name, t);
}

bool CheckpointWriter::contains(const std::string& name) const {
  for (const auto& [n, t] : tensors_)
    if (n == name) return true;
  return false;
}

void CheckpointWriter::write(const std::string& path) const {
  require_little_endian();
  json index = json::array();
  uint64_t offset = 0;
  // Half storage: the converted copies, written below in the same order.
  std::vector<std::vector<uint16_t>> halves;
  for (const auto& [name, t] : tensors_) {
    json shape = json::array();
    for (int d = 0; d < t.ndim(); ++d) shape.push_back(t.size(d));
    const uint64_t n = stored_bytes(t.shape(), half_);
    const void* bytes = t.data();
    if (half_) {
      std::vector<uint16_t> h(static_cast<size_t>(t.numel()));
      const float* src = t.data();
      for (size_t i = 0; i < h.size(); ++i) {
        h[i] = to_half(src[i]);
        if ((h[i] & 0x7c00u) == 0x7c00u && std::isfinite(src[i]))
          fail(path, name, "tensor '" + name + "' holds " + std::to_string(src[i]) + ", beyond the half range");
      }
      halves.push_back(std::move(h));
      bytes = halves.back().data();
    }
    json entry = {{"name", name}, {"shape", shape}, {"offset", offset},
                  {"crc32c", crc32c(bytes, static_cast<size_t>(n))}};
    if (half_) entry["dtype"] = "f16";
    index.push_back(std::move(entry));
    offset += n;
  }
  json head = {{"meta", meta_}, {"data_bytes", offset}, {"tensors", index}};
  const std::string text = head.dump();

  std::vector<unsigned char> pre(align_up(kPreambleBytes + text.size()), 0);
  std::memcpy(pre.data(), kMagic, 4);
  put_u32(pre.data() + 4, kCheckpointVersion);
  put_u64(pre.data() + 8, text.size());
  std::memcpy(pre.data() + kPreambleBytes, text.data(), text.size());

  const std::string tmp = path + ".tmp";
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) fail(path, "", "cannot create " + tmp + ": " + errno_text());
  bool ok = std::fwrite(pre.data(), 1, pre.size(), f) == pre.size();
  for (size_t i = 0; i < tensors_.size(); ++i) {
    if (!ok) break;
    const Tensor& t = tensors_[i].second;
    const size_t n = static_cast<size_t>(stored_bytes(t.shape(), half_));
    const void* bytes = half_ ? static_cast<const void*>(halves[i].data()) : static_cast<const void*>(t.data());
    ok = n == 0 || std::fwrite(bytes, 1, n, f) == n;
  }
  ok = ok && std::fflush(f) == 0 && ::fsync(fileno(f)) == 0;
  const std::string why = ok ? "" : errno_text();
  ok = (std::fclose(f) == 0) && ok;
  if (!ok) {
    std::remove(tmp.c_str());
    fail(path, "", "writing " + tmp + " failed: " + (why.empty() ? errno_text() : why));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string e = errno_text();
    std::remove(tmp.c_str());
    fail(path, "", "cannot rename " + tmp + " to the checkpoint: " + e);
  }
  // Make the rename itself durable.
  const size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
  int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

// ---------------------------------------------------------------- reader

CheckpointReader::CheckpointReader(const std::string& path) : path_(path) {
  require_little_endian();
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) fail(path, "", "cannot open checkpoint: " + errno_text());
  struct stat st {};
  if (::fstat(fileno(file_), &st) != 0 || !S_ISREG(st.st_mode)) {
    std::fclose(file_);
    file_ = nullptr;
    fail(path, "", "not a regular file");
  }
  // From here on the destructor does not run if we throw: close explicitly.
  try {
    const uint64_t size = static_cast<uint64_t>(st.st_size);
    if (size < kPreambleBytes)
      fail(path, "", "file is " + std::to_string(size) + " bytes, shorter than the " +
                         std::to_string(kPreambleBytes) +
                         "-byte checkpoint preamble (truncated, or not a checkpoint)");
    unsigned char pre[kPreambleBytes];
    if (std::fread(pre, 1, kPreambleBytes, file_) != kPreambleBytes)
      fail(path, "", "cannot read the checkpoint preamble: " + errno_text());
    if (std::memcmp(pre, kMagic, 4) != 0)
      fail(path, "", "not a caslayout checkpoint: magic " + magic_text(pre) + ", expected 'CLCK'");
    version_ = get_u32(pre + 4);
    if (version_ == 0 || version_ > kCheckpointVersion)
      fail(path, "", "format version " + std::to_string(version_) + ", this build reads 1.." +
                         std::to_string(kCheckpointVersion) +
                         (version_ > kCheckpointVersion ? " (written by a newer caslayout?)" : ""));
    const uint64_t head_len = get_u64(pre + 8);
    if (head_len == 0 || head_len > size - kPreambleBytes)
      fail(path, "", "JSON header of " + std::to_string(head_len) + " bytes does not fit in the " +
                         std::to_string(size) + "-byte file (truncated or corrupted)");
    std::string text(static_cast<size_t>(head_len), '\0');
    if (std::fread(text.data(), 1, text.size(), file_) != text.size())
      fail(path, "", "cannot read the JSON header: " + errno_text());
    json head;
    try {
      head = json::parse(text);
    } catch (const json::exception& e) {
      fail(path, "", std::string("JSON header is corrupted: ") + e.what());
    }
    if (!head.is_object()) fail(path, "", "JSON header is not an object (corrupted)");
    if (!head.contains("meta") || !head["meta"].is_object())
      fail(path, "/meta", "JSON header lacks the object \"meta\" (corrupted)");
    if (!head.contains("data_bytes") || !head["data_bytes"].is_number_unsigned())
      fail(path, "/data_bytes", "JSON header lacks the unsigned integer \"data_bytes\" (corrupted)");
    if (!head.contains("tensors") || !head["tensors"].is_array())
      fail(path, "/tensors", "JSON header lacks the array \"tensors\" (corrupted)");
    meta_ = head["meta"];
    data_bytes_ = head["data_bytes"].get<uint64_t>();
    data_start_ = align_up(kPreambleBytes + head_len);

    const json& list = head["tensors"];
    entries_.reserve(list.size());
    for (size_t i = 0; i < list.size(); ++i) {
      const json& t = list[i];
      const std::string where = "/tensors/" + std::to_string(i);
      if (!t.is_object() || !t.contains("name") || !t["name"].is_string() ||
          t["name"].get<std::string>().empty())
        fail(path, where, "tensor entry without a name (corrupted header)");
      CheckpointEntry e;
      e.name = t["name"].get<std::string>();
      const std::string tn = "tensor '" + e.name + "'";
      if (t.contains("dtype")) {
        if (!t["dtype"].is_string() || (t["dtype"] != "f16" && t["dtype"] != "f32"))
          fail(path, e.name, tn + ": dtype must be \"f32\" or \"f16\", got " + t["dtype"].dump() + " (corrupted header)");
        e.half = t["dtype"] == "f16";
      }
      const uint64_t elem = e.half ? 2 : 4;
      if (!t.contains("shape") || !t["shape"].is_array() || t["shape"].size() > kMaxDims)
        fail(path, e.name, tn + ": shape must be an array of at most " + std::to_string(kMaxDims) +
                               " dims (corrupted header)");
      uint64_t numel = 1;
      for (const json& d : t["shape"]) {
        if (!d.is_number_unsigned() || d.get<uint64_t>() > kMaxDim)
          fail(path, e.name, tn + ": shape " + t["shape"].dump() + " is not a list of sizes (corrupted header)");
        const uint64_t dv = d.get<uint64_t>();
        e.shape.push_back(static_cast<int64_t>(dv));
        // Compared by division before multiplying: no overflow on hostile sizes.
        const uint64_t cap = data_bytes_ / elem;
        const bool too_big = dv != 0 && numel > cap / dv;
        numel = too_big ? cap + 1 : numel * dv;
        if (numel > cap)
          fail(path, e.name, tn + " of shape " + t["shape"].dump() + " is larger than the " +
                                 std::to_string(data_bytes_) + "-byte data section (corrupted header)");
      }
      if (!t.contains("offset") || !t["offset"].is_number_unsigned() ||
          t["offset"].get<uint64_t>() % elem != 0)
        fail(path, e.name, tn + ": offset missing or not a multiple of " + std::to_string(elem) + " (corrupted header)");
      e.offset = t["offset"].get<uint64_t>();
      if (e.offset > data_bytes_ || numel * elem > data_bytes_ - e.offset)
        fail(path, e.name, tn + " at offset " + std::to_string(e.offset) + " overruns the " +
                               std::to_string(data_bytes_) + "-byte data section (corrupted header)");
      if (!t.contains("crc32c") || !t["crc32c"].is_number_unsigned() ||
          t["crc32c"].get<uint64_t>() > 0xffffffffull)
        fail(path, e.name, tn + ": checksum missing (corrupted header)");
      e.crc32c = static_cast<uint32_t>(t["crc32c"].get<uint64_t>());
      entries_.push_back(std::move(e));
    }
    // Names unique, extents disjoint.
    std::vector<const CheckpointEntry*> by_offset;
    for (const auto& e : entries_) by_offset.push_back(&e);
    std::sort(by_offset.begin(), by_offset.end(), [](const CheckpointEntry* a, const CheckpointEntry* b) {
      return a->offset != b->offset ? a->offset < b->offset : a->name < b->name;
    });
    for (size_t i = 1; i < by_offset.size(); ++i) {
      const CheckpointEntry& a = *by_offset[i - 1];
      const CheckpointEntry& b = *by_offset[i];
      if (stored_bytes(a.shape, a.half) > 0 && a.offset + stored_bytes(a.shape, a.half) > b.offset)
        fail(path, b.name, "tensor '" + b.name + "' overlaps tensor '" + a.name + "' (corrupted header)");
    }
    {
      std::vector<std::string> names;
      for (const auto& e : entries_) names.push_back(e.name);
      std::sort(names.begin(), names.end());
      auto dup = std::adjacent_find(names.begin(), names.end());
      if (dup != names.end()) fail(path, *dup, "tensor '" + *dup + "' appears twice (corrupted header)");
    }
    // The file length must be exactly what the header describes.
    const uint64_t want = data_start_ + data_bytes_;
    if (size < want) {
      const uint64_t have = size > data_start_ ? size - data_start_ : 0;
      std::string victim, detail;
      for (const CheckpointEntry* e : by_offset)
        if (e->offset + stored_bytes(e->shape, e->half) > have) {
          victim = e->name;
          detail = "; tensor '" + e->name + "' " + shape_text(e->shape) + " needs data bytes [" +
                   std::to_string(e->offset) + ", " + std::to_string(e->offset + stored_bytes(e->shape, e->half)) +
                   ") but only " + std::to_string(have) + " are present";
          break;
        }
      fail(path, victim, "truncated: the file is " + std::to_string(size) + " bytes, its header describes " +
                             std::to_string(want) + detail);
    }
    if (size > want)
      fail(path, "", std::to_string(size - want) + " unexpected bytes after the data section (corrupted)");
  } catch (...) {
    std::fclose(file_);
    file_ = nullptr;
    throw;
  }
}

CheckpointReader::~CheckpointReader() {
  if (file_) std::fclose(file_);
}

const CheckpointEntry* CheckpointReader::find(const std::string& name) const {
  for (const auto& e : entries_)
    if (e.name == name) return &e;
  return nullptr;
}

void CheckpointReader::check_matches(const std::vector<ExpectedTensor>& expected,
                                     const std::string& prefix) const {
  std::vector<std::string> missing, unexpected, misshaped;
  std::string first;
  auto note = [&first](const std::string& n) {
    if (first.empty()) first = n;
  };
  std::vector<std::string> wanted;
  for (const auto& x : expected) {
    wanted.push_back(x.name);
    const CheckpointEntry* e = find(x.name);
    if (!e) {
      missing.push_back(x.name + " " + shape_text(x.shape));
      note(x.name);
    } else if (e->shape != x.shape) {
      misshaped.push_back(x.name + " is " + shape_text(e->shape) + " in the file, the model expects " +
                          shape_text(x.shape));
      note(x.name);
    }
  }
  std::sort(wanted.begin(), wanted.end());
  for (const auto& e : entries_)
    if (e.name.compare(0, prefix.size(), prefix) == 0 &&
        !std::binary_search(wanted.begin(), wanted.end(), e.name)) {
      unexpected.push_back(e.name + " " + shape_text(e.shape));
      note(e.name);
    }
  const size_t problems = missing.size() + unexpected.size() + misshaped.size();
  if (problems == 0) return;
  std::ostringstream os;
  os << "checkpoint does not match what is being loaded" << (prefix.empty() ? "" : " under '" + prefix + "'")
     << " (" << problems << (problems == 1 ? " problem" : " problems") << ")";
  auto list = [&os](const char* what, const std::vector<std::string>& v) {
    if (v.empty()) return;
    os << "\n  " << what << " (" << v.size() << "):";
    for (const auto& s : v) os << "\n    " << s;
  };
  list("missing", missing);
  list("wrong shape", misshaped);
  list("unexpected", unexpected);
  fail(path_, first, os.str());
}

void CheckpointReader::read_entry(const CheckpointEntry& e, float* dst) const {
  const uint64_t n = stored_bytes(e.shape, e.half);
  std::vector<uint16_t> h(e.half ? static_cast<size_t>(e.shape.numel()) : 0);
  void* buf = e.half ? static_cast<void*>(h.data()) : static_cast<void*>(dst);
  if (n > 0) {
    if (::fseeko(file_, static_cast<off_t>(data_start_ + e.offset), SEEK_SET) != 0 ||
        std::fread(buf, 1, static_cast<size_t>(n), file_) != n)
      fail(path_, e.name, "cannot read tensor '" + e.name + "' (file truncated while open?)");
  }
  const uint32_t got = crc32c(buf, static_cast<size_t>(n));
  for (size_t i = 0; i < h.size(); ++i) dst[i] = from_half(h[i]);
  if (got != e.crc32c) {
    std::ostringstream os;
    os << "tensor '" << e.name << "' " << shape_text(e.shape) << " is corrupted (checksum " << std::hex
       << got << ", header says " << e.crc32c << ")";
    fail(path_, e.name, os.str());
  }
}

void CheckpointReader::read_into(const std::string& name, Tensor& dst) const {
  const CheckpointEntry* e = find(name);
  if (!e) fail(path_, name, "tensor '" + name + "' is missing");
  if (e->shape != dst.shape())
    fail(path_, name, "tensor '" + name + "' is " + shape_text(e->shape) + " in the file, expected " +
                          shape_text(dst.shape()));
  read_entry(*e, dst.data());
}

Tensor CheckpointReader::read(const std::string& name) const {
  const CheckpointEntry* e = find(name);
  if (!e) fail(path_, name, "tensor '" + name + "' is missing");
  Tensor t(e->shape);
  read_entry(*e, t.data());
  return t;
}

// ---------------------------------------------------------------- RNG state

json rng_state_to_json(const Rng& rng) {
  json a = json::array();
  for (uint64_t w : rng.state()) a.push_back(w);
  return a;
}

void rng_state_from_json(Rng& rng, const json& j, const std::string& file, const std::string& field) {
  Rng::State s{};
  if (!j.is_array() || j.size() != s.size())
    fail(file, field, "RNG state must be an array of " + std::to_string(s.size()) + " unsigned integers, got " +
                          j.dump());
  for (size_t i = 0; i < s.size(); ++i) {
    if (!j[i].is_number_unsigned())
      fail(file, field, "RNG state word " + std::to_string(i) + " is not an unsigned integer: " + j[i].dump());
    s[i] = j[i].get<uint64_t>();
  }
  rng.set_state(s);
}

}  // namespace caslayout
