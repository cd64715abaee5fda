#include "core/tensor.h"

#include <algorithm>
#include <cstring>

#include "core/allocator.h"
#include "core/error.h"

namespace caslayout {

Tensor::Storage::~Storage() { pool_free(ptr, capacity); }

Tensor::Tensor(const Shape& shape) : shape_(shape) {
  storage_ = std::make_shared<Storage>();
  storage_->ptr = pool_alloc(static_cast<size_t>(std::max<int64_t>(shape.numel(), 1)),
                             &storage_->capacity);
}

Tensor Tensor::zeros(const Shape& shape) { return full(shape, 0.f); }

Tensor Tensor::full(const Shape& shape, float value) {
  Tensor t(shape);
  t.fill(value);
  return t;
}

Tensor Tensor::from(const Shape& shape, const std::vector<float>& values) {
  CL_CHECK(static_cast<int64_t>(values.size()) == shape.numel(), "Tensor::from: ", values.size(),
           " values for shape ", shape.str());
  Tensor t(shape);
  if (!values.empty()) std::memcpy(t.data(), values.data(), values.size() * sizeof(float));
  return t;
}

float Tensor::at(std::initializer_list<int64_t> idx) const {
  CL_CHECK(static_cast<int>(idx.size()) == ndim(), "Tensor::at: ", idx.size(), " indices for shape ",
           shape_.str());
  int64_t flat = 0, i = 0;
  for (int64_t v : idx) {
    CL_CHECK(v >= 0 && v < shape_[static_cast<int>(i)], "Tensor::at: index out of range");
    flat = flat * shape_[static_cast<int>(i)] + v;
    ++i;
  }
  return data()[flat];
}

Tensor Tensor::view(const Shape& shape) const {
  CL_CHECK(shape.numel() == numel(), "view: cannot view ", shape_.str(), " as ", shape.str());
  Tensor t = *this;
  t.shape_ = shape;
  return t;
}

Tensor Tensor::rows(int64_t begin, int64_t end) const {
  CL_CHECK(ndim() >= 1 && begin >= 0 && begin <= end && end <= shape_[0], "rows: [", begin, ", ",
           end, ") of ", shape_.str());
  Tensor t = *this;
  int64_t row = shape_.prod(1, ndim());
  t.offset_ = offset_ + begin * row;
  t.shape_.at(0) = end - begin;
  return t;
}

Tensor Tensor::clone() const {
  Tensor t(shape_);
  if (numel()) std::memcpy(t.data(), data(), static_cast<size_t>(numel()) * sizeof(float));
  return t;
}

void Tensor::fill(float v) { std::fill_n(data(), numel(), v); }

void Tensor::copy_from(const Tensor& src) {
  CL_CHECK(src.numel() == numel(), "copy_from: ", src.shape().str(), " into ", shape_.str());
  if (numel() && src.data() != data())
    std::memmove(data(), src.data(), static_cast<size_t>(numel()) * sizeof(float));
}

std::vector<float> Tensor::to_vector() const { return std::vector<float>(data(), data() + numel()); }

MatMap Tensor::mat() {
  int64_t c = ndim() ? shape_.back() : 1;
  return MatMap(data(), c ? numel() / c : 0, c);
}

ConstMatMap Tensor::mat() const {
  int64_t c = ndim() ? shape_.back() : 1;
  return ConstMatMap(data(), c ? numel() / c : 0, c);
}

}  // namespace caslayout
