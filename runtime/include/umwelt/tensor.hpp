#pragma once
// Typed, strided views of device buffers.
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>
#include <vector>

#include "umwelt/buffer.hpp"
#include "umwelt/export.hpp"

namespace umwelt {

enum class DType { f32, i32, u32 };
UMWELT_API std::string_view to_string(DType t);
constexpr std::size_t dtype_size(DType) { return 4; }

using Shape = std::vector<std::size_t>;

// A view of part of a buffer as an n-d array: element offset, shape and strides
// (in elements). Strides of 0 repeat an element (broadcast). Views do not own
// memory beyond sharing the buffer.
class UMWELT_API Tensor {
 public:
  Tensor() = default;
  // A contiguous row-major view starting at element `offset`.
  Tensor(Buffer buffer, DType dtype, Shape shape, std::size_t offset = 0);
  Tensor(Buffer buffer, DType dtype, Shape shape, std::vector<std::size_t> strides, std::size_t offset);

  const Buffer& buffer() const { return buffer_; }
  DType dtype() const { return dtype_; }
  const Shape& shape() const { return shape_; }
  const std::vector<std::size_t>& strides() const { return strides_; }
  std::size_t offset() const { return offset_; }
  std::size_t rank() const { return shape_.size(); }
  std::size_t numel() const;
  bool is_contiguous() const;

  // Same elements, new shape (contiguous views only).
  Tensor reshape(Shape shape) const;
  // Dimensions reordered: result dim i is this view's dim order[i].
  Tensor permute(const std::vector<std::size_t>& order) const;
  // Elements [begin, end) of dimension `dim`.
  Tensor slice(std::size_t dim, std::size_t begin, std::size_t end) const;
  // NumPy broadcast of this view to `shape` (new leading dims, size-1 dims stretched).
  Tensor broadcast_to(const Shape& shape) const;

  std::string describe() const;  // "f32[2,3] strides [3,1] +0"

  // Whole-view transfers for contiguous views; T must be 4 bytes, and
  // `data` must hold numel() elements.
  template <class T>
  void upload(const std::vector<T>& data) const {
    check_transfer(sizeof(T), data.size());
    buffer_.upload(data.data(), data.size() * sizeof(T), offset_ * sizeof(T));
  }
  template <class T>
  std::vector<T> download() const {
    check_transfer(sizeof(T), numel());
    return buffer_.download_as<T>(offset_, numel());
  }
  // Queued whole-view transfers (the contract of Buffer::upload_async): `data`
  // stays alive and unchanged, and `out` untouched, until the Event completed.
  template <class T>
  Event upload_async(std::span<const T> data) const {
    check_transfer(sizeof(T), data.size());
    return buffer_.upload_async(data.data(), data.size_bytes(), offset_ * sizeof(T));
  }
  template <class T>
  Event upload_async(const std::vector<T>& data) const {
    return upload_async(std::span<const T>(data));
  }
  template <class T>
  Event upload_async(std::vector<T>&& data) const = delete;  // a temporary is gone before the copy runs
  // `out` must hold numel() elements.
  template <class T>
  Event download_async(std::span<T> out) const {
    check_transfer(sizeof(T), out.size());
    return buffer_.download_async(out.data(), out.size_bytes(), offset_ * sizeof(T));
  }
  // Resizes `out` to numel() elements, then queues the copy into it.
  template <class T>
  Event download_async(std::vector<T>& out) const {
    check_transfer(sizeof(T), numel());
    out.resize(numel());
    return download_async(std::span<T>(out));
  }

 private:
  void check_bounds() const;
  void check_transfer(std::size_t element_size, std::size_t count) const;
  Buffer buffer_;
  DType dtype_ = DType::f32;
  Shape shape_;
  std::vector<std::size_t> strides_;
  std::size_t offset_ = 0;
};

// Shape of NumPy broadcasting of a and b; throws invalid_argument if incompatible.
UMWELT_API Shape broadcast_shapes(const Shape& a, const Shape& b);
UMWELT_API std::string to_string(const Shape& s);
// Product of the dimensions; throws invalid_argument if it overflows.
UMWELT_API std::size_t checked_numel(const Shape& shape);

}  // namespace umwelt
