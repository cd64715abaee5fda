#pragma once
// IndexTensor: integer indices (class targets, token ids, gather/scatter
// positions) kept apart from the float Tensor so that an index can never be
// fed to arithmetic by mistake and never loses precision. Plain data, row-major,
// up to 4 dims like Tensor. Ops that take one validate every index they use.
#include <cstdint>
#include <vector>

#include "core/error.h"
#include "core/shape.h"

namespace caslayout {

struct IndexTensor {
  Shape shape;
  std::vector<int32_t> data;

  IndexTensor() = default;
  IndexTensor(const Shape& s, std::vector<int32_t> values) : shape(s), data(std::move(values)) {
    CL_CHECK(static_cast<int64_t>(data.size()) == shape.numel(), "IndexTensor: ", data.size(),
             " values for shape ", shape.str());
  }
  // All entries equal to `value`.
  static IndexTensor full(const Shape& s, int32_t value) {
    return IndexTensor(s, std::vector<int32_t>(static_cast<size_t>(s.numel()), value));
  }

  int64_t numel() const { return static_cast<int64_t>(data.size()); }
  int ndim() const { return shape.ndim(); }
  int64_t size(int i) const { return shape[i]; }
  int32_t operator[](int64_t i) const { return data[static_cast<size_t>(i)]; }
  int32_t& operator[](int64_t i) { return data[static_cast<size_t>(i)]; }
};

}  // namespace caslayout
