#pragma once
// One numpy array as read from a .npy member: dtype, shape and raw
// little-endian bytes, with checked conversions. Supported dtypes: <f4 <f8 <i4
// <i8 |u1 |b1 and <U (UTF-32 strings); C order only; 0-d arrays have shape {}.
#include <cstdint>
#include <string>
#include <vector>

namespace caslayout::data {

enum class DType { F4, F8, I4, I8, U1, B1, Str };

struct NpyArray {
  DType dtype = DType::F4;
  std::string descr;           // as written in the header, e.g. "<f4", "<U36"
  size_t item_size = 0;        // bytes per element (4 * chars for <U)
  std::vector<int64_t> shape;  // {} for 0-d
  std::vector<uint8_t> data;   // numel * item_size bytes

  size_t numel() const;
  bool is_float() const { return dtype == DType::F4 || dtype == DType::F8; }
  bool is_integer() const { return dtype == DType::I4 || dtype == DType::I8 || dtype == DType::U1 || dtype == DType::B1; }
  std::string shape_str() const;  // "(4, 3)", "()"
  // Numeric dtypes only (InternalError otherwise: callers check the dtype first).
  std::vector<double> to_doubles() const;
  std::vector<int64_t> to_ints() const;
  // <U only: each element decoded from UTF-32 to UTF-8, trailing NULs removed.
  std::vector<std::string> to_strings() const;
};

// Parses a .npy byte buffer. `where` names it in errors ("boxes.npz/sizes.npy").
// Throws InputError on a bad magic, header, unsupported dtype, Fortran order, or
// a data size that does not match the shape.
NpyArray parse_npy(const std::vector<uint8_t>& bytes, const std::string& file, const std::string& member);

// Serialises an array to .npy (version 1.0), for fixtures and exports.
std::vector<uint8_t> write_npy(const NpyArray& a);
NpyArray make_npy_f4(const std::vector<int64_t>& shape, const std::vector<float>& v);
NpyArray make_npy_f8(const std::vector<int64_t>& shape, const std::vector<double>& v);
NpyArray make_npy_i8(const std::vector<int64_t>& shape, const std::vector<int64_t>& v);
NpyArray make_npy_u1(const std::vector<int64_t>& shape, const std::vector<uint8_t>& v);
NpyArray make_npy_str(const std::vector<int64_t>& shape, const std::vector<std::string>& v);

}  // namespace caslayout::data
