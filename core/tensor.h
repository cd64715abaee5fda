#pragma once
// Tensor: a contiguous, row-major float32 array of up to 4 dims over shared,
// pooled storage. Copying a Tensor shares the storage (like a handle); views
// (view(), rows()) alias it; clone() copies. There are no strided views: ops that
// reorder data (permute, transpose) produce new contiguous tensors, which keeps
// every kernel a plain loop or a plain GEMM.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "core/shape.h"

namespace caslayout {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatMap = Eigen::Map<RowMatrix>;
using ConstMatMap = Eigen::Map<const RowMatrix>;
using VecMap = Eigen::Map<Eigen::ArrayXf>;
using ConstVecMap = Eigen::Map<const Eigen::ArrayXf>;

class Tensor {
 public:
  Tensor() = default;
  // Uninitialised storage from the pool.
  explicit Tensor(const Shape& shape);
  static Tensor zeros(const Shape& shape);
  static Tensor full(const Shape& shape, float value);
  static Tensor from(const Shape& shape, const std::vector<float>& values);

  bool defined() const { return static_cast<bool>(storage_); }
  const Shape& shape() const { return shape_; }
  int ndim() const { return shape_.ndim(); }
  int64_t size(int i) const { return shape_[i]; }
  int64_t numel() const { return shape_.numel(); }
  float* data() { return storage_ ? storage_->ptr + offset_ : nullptr; }
  const float* data() const { return storage_ ? storage_->ptr + offset_ : nullptr; }
  float& operator[](int64_t i) { return data()[i]; }
  float operator[](int64_t i) const { return data()[i]; }
  // Element at a multi-index (slow; for tests and small glue code).
  float at(std::initializer_list<int64_t> idx) const;

  // Same storage, new shape with the same numel.
  Tensor view(const Shape& shape) const;
  // Rows [begin, end) along dim 0, aliasing the storage.
  Tensor rows(int64_t begin, int64_t end) const;
  Tensor clone() const;
  void fill(float v);
  void zero() { fill(0.f); }
  void copy_from(const Tensor& src);  // same numel required
  bool shares_storage(const Tensor& o) const { return storage_ == o.storage_; }
  std::vector<float> to_vector() const;

  // The tensor as a (numel / last) x last row-major matrix.
  MatMap mat();
  ConstMatMap mat() const;
  VecMap vec() { return VecMap(data(), numel()); }
  ConstVecMap vec() const { return ConstVecMap(data(), numel()); }

 private:
  struct Storage {
    float* ptr = nullptr;
    size_t capacity = 0;
    ~Storage();
  };
  std::shared_ptr<Storage> storage_;
  int64_t offset_ = 0;
  Shape shape_;
};

}  // namespace caslayout
