#pragma once
// Shape of a Tensor: up to 4 dimensions, row-major. Dimension letters used in
// shape comments across the code base: B batch, N nodes (slots), C width,
// H heads, D head dim, M context tokens, E edges, K classes.
#include <array>
#include <cstdint>
#include <initializer_list>
#include <string>

namespace caslayout {

constexpr int kMaxDims = 4;

class Shape {
 public:
  Shape() = default;
  Shape(std::initializer_list<int64_t> dims);
  template <typename It>
  static Shape from_range(It begin, It end) {
    Shape s;
    for (It it = begin; it != end; ++it) s.push_back(static_cast<int64_t>(*it));
    return s;
  }

  int ndim() const { return nd_; }
  int64_t operator[](int i) const;  // negative i counts from the back
  int64_t& at(int i);
  int64_t back() const { return (*this)[-1]; }
  int64_t numel() const;
  void push_back(int64_t d);
  // Product of dims [begin, end).
  int64_t prod(int begin, int end) const;
  bool operator==(const Shape& o) const;
  bool operator!=(const Shape& o) const { return !(*this == o); }
  std::string str() const;  // "[2, 3, 4]"

 private:
  int nd_ = 0;
  std::array<int64_t, kMaxDims> d_{};
};

}  // namespace caslayout
