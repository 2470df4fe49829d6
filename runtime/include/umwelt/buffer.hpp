#pragma once
// Device buffers: explicit upload/download (blocking or queued) and mapped host access.
#include <cstddef>
#include <memory>
#include <span>
#include <vector>

#include "umwelt/event.hpp"
#include "umwelt/export.hpp"

namespace umwelt {
namespace detail {
struct BufferImpl;
struct Access;
}  // namespace detail

class Context;
class Mapping;

// A block of device memory, shared by copies of this handle; freed when the last
// copy (and the last queued dispatch that uses it) is gone.
//
// Transfers run on the context's in-order queue, like the kernel calls: after
// the work submitted before them, before the work submitted after them.
//   - upload / download / map block until done.
//   - upload_async / download_async return at once with an Event. The host
//     memory (src, dst) must stay valid, and for an upload unchanged, until the
//     transfer completed: Event::wait() returned, Event::done() returned true,
//     or Context::finish() returned (destroying the context finishes its
//     queue too: memory of transfers nobody waited for must outlive it).
//     Only then does dst hold the data.
//     A download sees every earlier kernel's writes; an upload is never seen by
//     earlier kernels, even on devices that share memory with the host.
//     (Vulkan copies through a reused staging ring: a transfer waits only when
//     the ring is full of data still in flight.)
// Zero bytes: nothing is queued and the Event is complete. Out-of-range
// offset/size: Error(invalid_argument) naming both and the buffer's size.
class UMWELT_API Buffer {
 public:
  Buffer() = default;

  bool valid() const { return impl_ != nullptr; }
  std::size_t bytes() const;

  void upload(const void* src, std::size_t bytes, std::size_t offset = 0) const;
  void download(void* dst, std::size_t bytes, std::size_t offset = 0) const;
  Event upload_async(const void* src, std::size_t bytes, std::size_t offset = 0) const;
  Event download_async(void* dst, std::size_t bytes, std::size_t offset = 0) const;

  template <class T>
  void upload(std::span<const T> data, std::size_t offset_elements = 0) const {
    upload(data.data(), data.size_bytes(), offset_elements * sizeof(T));
  }
  template <class T>
  void upload(const std::vector<T>& data, std::size_t offset_elements = 0) const {
    upload(std::span<const T>(data), offset_elements);
  }
  // The whole buffer (or `count` elements from element `first`) as T.
  template <class T>
  std::vector<T> download_as(std::size_t first = 0, std::size_t count = std::size_t(-1)) const {
    if (count == std::size_t(-1)) count = bytes() / sizeof(T) - first;
    std::vector<T> out(count);
    download(out.data(), count * sizeof(T), first * sizeof(T));
    return out;
  }

  // Host access to the whole buffer until the Mapping is destroyed. Writes made
  // through it are visible to work submitted after the Mapping is gone.
  Mapping map() const;

 private:
  // Internal: made by Context::alloc; the runtime reaches the device buffer
  // through detail::Access (runtime/src/access.hpp).
  friend class Context;
  friend struct detail::Access;
  explicit Buffer(std::shared_ptr<detail::BufferImpl> impl) : impl_(std::move(impl)) {}
  detail::BufferImpl* impl() const { return impl_.get(); }
  const std::shared_ptr<detail::BufferImpl>& shared_impl() const { return impl_; }
  std::shared_ptr<detail::BufferImpl> impl_;
};

class UMWELT_API Mapping {
 public:
  Mapping(const Mapping&) = delete;
  Mapping& operator=(const Mapping&) = delete;
  Mapping(Mapping&& other) noexcept;
  ~Mapping();

  void* data() const { return data_; }
  std::size_t bytes() const { return bytes_; }
  template <class T>
  std::span<T> as() const {
    return {static_cast<T*>(data_), bytes_ / sizeof(T)};
  }

 private:
  friend class Buffer;
  Mapping(std::shared_ptr<detail::BufferImpl> impl, void* data, std::size_t bytes)
      : impl_(std::move(impl)), data_(data), bytes_(bytes) {}
  std::shared_ptr<detail::BufferImpl> impl_;
  void* data_ = nullptr;
  std::size_t bytes_ = 0;
};

}  // namespace umwelt
