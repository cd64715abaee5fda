#include "data/npy_array.h"

#include <cstring>
#include <sstream>

#include "core/error.h"

namespace caslayout::data {

namespace {

// A tiny parser for the Python dict literal of the .npy header, e.g.
// {'descr': '<f4', 'fortran_order': False, 'shape': (4, 3), }
struct HeaderParser {
  const std::string& s;
  size_t i = 0;
  const std::string& file;
  const std::string& member;
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(SourceLoc{file, 0, 0, member}, "bad .npy header: " + what + " in " + s.substr(0, 120));
  }
  void ws() {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n')) ++i;
  }
  bool eat(char c) {
    ws();
    if (i < s.size() && s[i] == c) return ++i, true;
    return false;
  }
  std::string str() {
    ws();
    if (i >= s.size() || (s[i] != '\'' && s[i] != '"')) fail("expected a quoted string");
    char q = s[i++];
    size_t j = s.find(q, i);
    if (j == std::string::npos) fail("unterminated string");
    std::string v = s.substr(i, j - i);
    i = j + 1;
    return v;
  }
  std::string word() {
    ws();
    size_t j = i;
    while (j < s.size() && std::isalpha(static_cast<unsigned char>(s[j]))) ++j;
    std::string v = s.substr(i, j - i);
    i = j;
    return v;
  }
  std::vector<int64_t> tuple() {
    if (!eat('(')) fail("expected a shape tuple");
    std::vector<int64_t> dims;
    while (true) {
      if (eat(')')) break;
      ws();
      int64_t v = 0;
      size_t start = i;
      while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) {
        if (v > (int64_t{1} << 40)) fail("dimension too large");
        v = v * 10 + (s[i++] - '0');
      }
      if (i == start) fail("expected a non-negative integer dimension");
      dims.push_back(v);
      if (dims.size() > 8) fail("more than 8 dimensions");
      if (!eat(',')) {
        if (!eat(')')) fail("expected ',' or ')' in the shape");
        break;
      }
    }
    return dims;
  }
};

size_t dtype_size(DType t) {
  switch (t) {
    case DType::F4: case DType::I4: return 4;
    case DType::F8: case DType::I8: return 8;
    case DType::U1: case DType::B1: return 1;
    case DType::Str: return 4;
  }
  return 0;
}

template <typename T>
T load_le(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));  // the host is little-endian (x86-64), as are <f4/<i8 ...
  return v;
}

void append_utf8(std::string& out, uint32_t cp) {
  if (cp < 0x80) out += static_cast<char>(cp);
  else if (cp < 0x800) out += static_cast<char>(0xC0 | (cp >> 6)), out += static_cast<char>(0x80 | (cp & 0x3F));
  else if (cp < 0x10000)
    out += static_cast<char>(0xE0 | (cp >> 12)), out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F)),
        out += static_cast<char>(0x80 | (cp & 0x3F));
  else if (cp < 0x110000)
    out += static_cast<char>(0xF0 | (cp >> 18)), out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F)),
        out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F)), out += static_cast<char>(0x80 | (cp & 0x3F));
  else out += '?';
}

std::vector<uint32_t> utf8_to_codepoints(const std::string& s) {
  std::vector<uint32_t> cps;
  for (size_t i = 0; i < s.size();) {
    unsigned char c = static_cast<unsigned char>(s[i]);
    int n = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 1;
    uint32_t cp = n == 1 ? c : n == 2 ? (c & 0x1F) : n == 3 ? (c & 0x0F) : (c & 0x07);
    for (int k = 1; k < n && i + k < s.size(); ++k) cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3F);
    cps.push_back(cp);
    i += n;
  }
  return cps;
}

}  // namespace

size_t NpyArray::numel() const {
  size_t n = 1;
  for (int64_t d : shape) n *= static_cast<size_t>(d);
  return n;
}

std::string NpyArray::shape_str() const {
  std::ostringstream os;
  os << '(';
  for (size_t i = 0; i < shape.size(); ++i) os << (i ? ", " : "") << shape[i];
  if (shape.size() == 1) os << ',';
  os << ')';
  return os.str();
}

std::vector<double> NpyArray::to_doubles() const {
  size_t n = numel();
  CL_CHECK(dtype != DType::Str && data.size() == n * item_size, "to_doubles on ", descr);
  std::vector<double> out(n);
  const uint8_t* p = data.data();
  for (size_t i = 0; i < n; ++i) {
    switch (dtype) {
      case DType::F4: out[i] = load_le<float>(p + 4 * i); break;
      case DType::F8: out[i] = load_le<double>(p + 8 * i); break;
      case DType::I4: out[i] = load_le<int32_t>(p + 4 * i); break;
      case DType::I8: out[i] = static_cast<double>(load_le<int64_t>(p + 8 * i)); break;
      case DType::U1: case DType::B1: out[i] = p[i]; break;
      case DType::Str: break;
    }
  }
  return out;
}

std::vector<int64_t> NpyArray::to_ints() const {
  size_t n = numel();
  CL_CHECK(is_integer() && data.size() == n * item_size, "to_ints on ", descr);
  std::vector<int64_t> out(n);
  const uint8_t* p = data.data();
  for (size_t i = 0; i < n; ++i) {
    switch (dtype) {
      case DType::I4: out[i] = load_le<int32_t>(p + 4 * i); break;
      case DType::I8: out[i] = load_le<int64_t>(p + 8 * i); break;
      default: out[i] = p[i]; break;
    }
  }
  return out;
}

std::vector<std::string> NpyArray::to_strings() const {
  CL_CHECK(dtype == DType::Str, "to_strings on ", descr);
  size_t n = numel();
  std::vector<std::string> out(n);
  size_t chars = item_size / 4;
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* p = data.data() + i * item_size;
    for (size_t c = 0; c < chars; ++c) {
      uint32_t cp = load_le<uint32_t>(p + 4 * c);
      if (cp == 0) break;
      append_utf8(out[i], cp);
    }
  }
  return out;
}

[[noreturn]] void npy_fail(const std::string& file, const std::string& member, const std::string& what) {
  throw InputError(SourceLoc{file, 0, 0, member}, what);
}

NpyArray parse_npy(const std::vector<uint8_t>& b, const std::string& file, const std::string& member) {
  auto fail = [&](const std::string& what) { npy_fail(file, member, what); };
  static const uint8_t kMagic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};
  if (b.size() < 10 || std::memcmp(b.data(), kMagic, 6) != 0) fail("not a .npy array (bad magic bytes)");
  uint8_t major = b[6];
  size_t header_len = 0, header_start = 0;
  if (major == 1) {
    header_len = b[8] | (b[9] << 8);
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (b.size() < 12) fail("truncated .npy header");
    header_len = b[8] | (b[9] << 8) | (static_cast<size_t>(b[10]) << 16) | (static_cast<size_t>(b[11]) << 24);
    header_start = 12;
  } else {
    fail(detail::cat("unsupported .npy format version ", int(major)));
  }
  if (header_len > b.size() - header_start) fail("truncated .npy header");
  std::string header(reinterpret_cast<const char*>(&b[header_start]), header_len);
  HeaderParser hp{header, 0, file, member};
  NpyArray a;
  bool got_descr = false, got_shape = false, fortran = false;
  if (!hp.eat('{')) hp.fail("expected '{'");
  while (!hp.eat('}')) {
    std::string key = hp.str();
    if (!hp.eat(':')) hp.fail("expected ':'");
    if (key == "descr") {
      a.descr = hp.str();
      got_descr = true;
    } else if (key == "fortran_order") {
      std::string w = hp.word();
      if (w != "True" && w != "False") hp.fail("fortran_order must be True or False");
      fortran = w == "True";
    } else if (key == "shape") {
      a.shape = hp.tuple();
      got_shape = true;
    } else {
      hp.fail("unexpected key '" + key + "'");
    }
    if (!hp.eat(',')) {
      if (!hp.eat('}')) hp.fail("expected ',' or '}'");
      break;
    }
  }
  if (!got_descr || !got_shape) hp.fail("missing 'descr' or 'shape'");
  if (fortran) fail("Fortran-ordered arrays are not supported (save with C order)");
  const std::string& d = a.descr;
  if (d == "<f4") a.dtype = DType::F4;
  else if (d == "<f8") a.dtype = DType::F8;
  else if (d == "<i4") a.dtype = DType::I4;
  else if (d == "<i8") a.dtype = DType::I8;
  else if (d == "|u1") a.dtype = DType::U1;
  else if (d == "|b1") a.dtype = DType::B1;
  else if (d.size() >= 3 && d[0] == '<' && d[1] == 'U') {
    size_t chars = 0;
    for (size_t k = 2; k < d.size(); ++k) {
      if (!std::isdigit(static_cast<unsigned char>(d[k])) || chars > 100000) fail("unsupported dtype '" + d + "'");
      chars = chars * 10 + (d[k] - '0');
    }
    if (chars == 0) fail("unsupported dtype '" + d + "'");
    a.dtype = DType::Str;
    a.item_size = 4 * chars;
  } else {
    fail("unsupported dtype '" + d + "' (supported: <f4 <f8 <i4 <i8 |u1 |b1 <U; little-endian only)");
  }
  if (a.dtype != DType::Str) a.item_size = dtype_size(a.dtype);
  // Bound the element count by the bytes actually present before trusting it.
  size_t payload = b.size() - header_start - header_len;
  size_t n = 1;
  for (int64_t dim : a.shape) {
    if (dim != 0 && n > payload / static_cast<size_t>(dim) + 1) fail("shape " + a.shape_str() + " is larger than the data");
    n *= static_cast<size_t>(dim);
  }
  if (n > payload / a.item_size + 1 || n * a.item_size != payload)
    fail(detail::cat("data size mismatch: shape ", a.shape_str(), " of ", d, " needs ", n * a.item_size,
                     " bytes, the member has ", payload));
  a.data.assign(b.begin() + static_cast<long>(header_start + header_len), b.end());
  return a;
}

std::vector<uint8_t> write_npy(const NpyArray& a) {
  std::ostringstream h;
  h << "{'descr': '" << a.descr << "', 'fortran_order': False, 'shape': " << a.shape_str() << ", }";
  std::string header = h.str();
  size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::vector<uint8_t> out = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0};
  out.push_back(header.size() & 0xff);
  out.push_back((header.size() >> 8) & 0xff);
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), a.data.begin(), a.data.end());
  return out;
}

namespace {
template <typename T>
NpyArray make_numeric(DType t, const char* descr, const std::vector<int64_t>& shape, const std::vector<T>& v) {
  NpyArray a;
  a.dtype = t;
  a.descr = descr;
  a.item_size = sizeof(T);
  a.shape = shape;
  CL_CHECK(a.numel() == v.size(), "make_npy: ", v.size(), " values for shape ", a.shape_str());
  a.data.resize(v.size() * sizeof(T));
  if (!v.empty()) std::memcpy(a.data.data(), v.data(), a.data.size());
  return a;
}
}  // namespace

NpyArray make_npy_f4(const std::vector<int64_t>& s, const std::vector<float>& v) { return make_numeric(DType::F4, "<f4", s, v); }
NpyArray make_npy_f8(const std::vector<int64_t>& s, const std::vector<double>& v) { return make_numeric(DType::F8, "<f8", s, v); }
NpyArray make_npy_i8(const std::vector<int64_t>& s, const std::vector<int64_t>& v) { return make_numeric(DType::I8, "<i8", s, v); }
NpyArray make_npy_u1(const std::vector<int64_t>& s, const std::vector<uint8_t>& v) { return make_numeric(DType::U1, "|u1", s, v); }

NpyArray make_npy_str(const std::vector<int64_t>& shape, const std::vector<std::string>& v) {
  NpyArray a;
  a.dtype = DType::Str;
  a.shape = shape;
  CL_CHECK(a.numel() == v.size(), "make_npy_str: ", v.size(), " values for shape ", a.shape_str());
  std::vector<std::vector<uint32_t>> cps;
  size_t chars = 1;
  for (const auto& s : v) cps.push_back(utf8_to_codepoints(s)), chars = std::max(chars, cps.back().size());
  a.descr = "<U" + std::to_string(chars);
  a.item_size = 4 * chars;
  a.data.assign(v.size() * a.item_size, 0);
  for (size_t i = 0; i < v.size(); ++i)
    for (size_t c = 0; c < cps[i].size(); ++c) std::memcpy(&a.data[i * a.item_size + 4 * c], &cps[i][c], 4);
  return a;
}

}  // namespace caslayout::data
