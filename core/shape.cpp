#include "core/shape.h"

#include <sstream>

#include "core/error.h"

namespace caslayout {

Shape::Shape(std::initializer_list<int64_t> dims) {
  for (int64_t d : dims) push_back(d);
}

int64_t Shape::operator[](int i) const {
  if (i < 0) i += nd_;
  CL_CHECK(i >= 0 && i < nd_, "dim ", i, " out of range for shape ", str());
  return d_[static_cast<size_t>(i)];
}

int64_t& Shape::at(int i) {
  if (i < 0) i += nd_;
  CL_CHECK(i >= 0 && i < nd_, "dim ", i, " out of range for shape ", str());
  return d_[static_cast<size_t>(i)];
}

int64_t Shape::numel() const { return prod(0, nd_); }

int64_t Shape::prod(int begin, int end) const {
  int64_t n = 1;
  for (int i = begin; i < end; ++i) n *= d_[static_cast<size_t>(i)];
  return n;
}

void Shape::push_back(int64_t d) {
  CL_CHECK(nd_ < kMaxDims, "a tensor has at most ", kMaxDims, " dims");
  CL_CHECK(d >= 0, "negative dimension ", d);
  d_[static_cast<size_t>(nd_++)] = d;
}

bool Shape::operator==(const Shape& o) const {
  if (nd_ != o.nd_) return false;
  for (int i = 0; i < nd_; ++i)
    if (d_[static_cast<size_t>(i)] != o.d_[static_cast<size_t>(i)]) return false;
  return true;
}

std::string Shape::str() const {
  std::ostringstream os;
  os << '[';
  for (int i = 0; i < nd_; ++i) os << (i ? ", " : "") << d_[static_cast<size_t>(i)];
  os << ']';
  return os.str();
}

}  // namespace caslayout
