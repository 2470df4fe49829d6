#include "umwelt/tensor.hpp"

#include <algorithm>
#include <numeric>
#include <sstream>

#include "umwelt/error.hpp"

namespace umwelt {

std::string_view to_string(DType t) {
  switch (t) {
    case DType::f32: return "f32";
    case DType::i32: return "i32";
    case DType::u32: return "u32";
  }
  return "?";
}

std::size_t checked_numel(const Shape& shape) {
  std::size_t n = 1;
  for (auto d : shape)
    if (__builtin_mul_overflow(n, d, &n))
      throw Error(ErrorCode::invalid_argument, "shape " + to_string(shape) + " has more than 2^64 elements");
  return n;
}

std::string to_string(const Shape& s) {
  std::ostringstream o;
  o << '[';
  for (std::size_t i = 0; i < s.size(); ++i) o << (i ? "," : "") << s[i];
  o << ']';
  return o.str();
}

namespace {
std::vector<std::size_t> row_major_strides(const Shape& shape) {
  std::vector<std::size_t> st(shape.size());
  std::size_t s = 1;
  for (std::size_t i = shape.size(); i-- > 0;) {
    st[i] = s;
    s *= shape[i];
  }
  return st;
}
}  // namespace

Tensor::Tensor(Buffer buffer, DType dtype, Shape shape, std::size_t offset)
    : Tensor(std::move(buffer), dtype, shape, row_major_strides(shape), offset) {}

Tensor::Tensor(Buffer buffer, DType dtype, Shape shape, std::vector<std::size_t> strides, std::size_t offset)
    : buffer_(std::move(buffer)), dtype_(dtype), shape_(std::move(shape)), strides_(std::move(strides)), offset_(offset) {
  if (strides_.size() != shape_.size())
    throw Error(ErrorCode::invalid_argument, "tensor " + to_string(shape_) + ": " + std::to_string(strides_.size()) +
                                                 " strides for " + std::to_string(shape_.size()) + " dimensions");
  check_bounds();
}

void Tensor::check_bounds() const {
  checked_numel(shape_);  // throws on an element count that overflows
  if (numel() == 0) return;
  std::size_t last = offset_;
  for (std::size_t i = 0; i < shape_.size(); ++i) {
    std::size_t step = 0;
    if (__builtin_mul_overflow(shape_[i] - 1, strides_[i], &step) || __builtin_add_overflow(last, step, &last))
      throw Error(ErrorCode::invalid_argument, "tensor " + describe() + " addresses more than 2^64 elements");
  }
  const std::size_t capacity = buffer_.bytes() / dtype_size(dtype_);
  if (last >= capacity)
    throw Error(ErrorCode::invalid_argument, "tensor " + describe() + " reaches element " + std::to_string(last) +
                                                 " of a buffer holding " + std::to_string(capacity) + " elements");
}

void Tensor::check_transfer(std::size_t element_size, std::size_t count) const {
  if (element_size != dtype_size(dtype_))
    throw Error(ErrorCode::invalid_argument, "transfer of " + std::to_string(element_size) + "-byte elements to " + describe());
  if (count != numel())
    throw Error(ErrorCode::invalid_argument,
                "transfer of " + std::to_string(count) + " elements to " + describe() + " of " + std::to_string(numel()));
  if (!is_contiguous()) throw Error(ErrorCode::invalid_argument, "transfer to non-contiguous " + describe());
}

std::size_t Tensor::numel() const {
  return std::accumulate(shape_.begin(), shape_.end(), std::size_t{1}, std::multiplies<>());
}

bool Tensor::is_contiguous() const {
  std::size_t s = 1;
  for (std::size_t i = shape_.size(); i-- > 0;) {
    if (shape_[i] != 1 && strides_[i] != s) return false;
    s *= shape_[i];
  }
  return true;
}

Tensor Tensor::reshape(Shape shape) const {
  const std::size_t n = std::accumulate(shape.begin(), shape.end(), std::size_t{1}, std::multiplies<>());
  if (n != numel())
    throw Error(ErrorCode::invalid_argument,
                "cannot reshape " + describe() + " to " + to_string(shape) + ": element counts differ");
  if (!is_contiguous())
    throw Error(ErrorCode::invalid_argument, "cannot reshape non-contiguous " + describe());
  return Tensor(buffer_, dtype_, std::move(shape), offset_);
}

Tensor Tensor::permute(const std::vector<std::size_t>& order) const {
  std::vector<std::size_t> seen(order);
  std::sort(seen.begin(), seen.end());
  for (std::size_t i = 0; i < seen.size(); ++i)
    if (seen[i] != i || seen.size() != rank())
      throw Error(ErrorCode::invalid_argument, "permute of " + describe() + ": order is not a permutation of its dims");
  Shape s(rank());
  std::vector<std::size_t> st(rank());
  for (std::size_t i = 0; i < rank(); ++i) {
    s[i] = shape_[order[i]];
    st[i] = strides_[order[i]];
  }
  return Tensor(buffer_, dtype_, s, st, offset_);
}

Tensor Tensor::slice(std::size_t dim, std::size_t begin, std::size_t end) const {
  if (dim >= rank() || begin > end || end > shape_[dim])
    throw Error(ErrorCode::invalid_argument, "slice [" + std::to_string(begin) + "," + std::to_string(end) +
                                                 ") of dim " + std::to_string(dim) + " is outside " + describe());
  Shape s = shape_;
  s[dim] = end - begin;
  return Tensor(buffer_, dtype_, s, strides_, offset_ + begin * strides_[dim]);
}

Tensor Tensor::broadcast_to(const Shape& shape) const {
  if (shape.size() < rank())
    throw Error(ErrorCode::invalid_argument, "cannot broadcast " + describe() + " to lower rank " + to_string(shape));
  const std::size_t lead = shape.size() - rank();
  std::vector<std::size_t> st(shape.size(), 0);
  for (std::size_t i = 0; i < rank(); ++i) {
    if (shape_[i] == shape[lead + i]) {
      st[lead + i] = strides_[i];
    } else if (shape_[i] != 1) {
      throw Error(ErrorCode::invalid_argument, "cannot broadcast " + describe() + " to " + to_string(shape));
    }
  }
  return Tensor(buffer_, dtype_, shape, st, offset_);
}

std::string Tensor::describe() const {
  std::ostringstream o;
  o << to_string(dtype_) << to_string(shape_) << " strides " << to_string(strides_) << " +" << offset_;
  return o.str();
}

Shape broadcast_shapes(const Shape& a, const Shape& b) {
  const std::size_t r = std::max(a.size(), b.size());
  Shape out(r);
  for (std::size_t i = 0; i < r; ++i) {
    const std::size_t da = i < r - a.size() ? 1 : a[i - (r - a.size())];
    const std::size_t db = i < r - b.size() ? 1 : b[i - (r - b.size())];
    if (da != db && da != 1 && db != 1)
      throw Error(ErrorCode::invalid_argument,
                  "shapes " + to_string(a) + " and " + to_string(b) + " do not broadcast (dim " + std::to_string(i) + ")");
    out[i] = da == 1 ? db : da;
  }
  return out;
}

}  // namespace umwelt
