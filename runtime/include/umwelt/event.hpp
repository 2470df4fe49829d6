#pragma once
// Completion and device time of work on a context's in-order queue: kernel
// dispatches (ops::*) and asynchronous transfers (Buffer::upload_async, ...).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "umwelt/export.hpp"

namespace umwelt {
namespace detail {
struct DispatchRecord;
}  // namespace detail

// Completion and timing of submitted work. Cheap to copy. An Event with no
// operations (default, or a zero-byte transfer) is complete.
class UMWELT_API Event {
 public:
  Event() = default;
  // Blocks until every operation behind the event completed; rethrows a device error.
  void wait() const;
  // True once every operation completed (polls, never blocks). For a download
  // the data is in host memory once wait() returned or done() returned true.
  bool done() const;
  // Device time of the operations behind this event, in nanoseconds (waits first):
  // OpenCL profiling events, Vulkan timestamp queries, or the CPU clock. For a
  // transfer it is the copy on the device's queue (Vulkan: the staging copy;
  // cpu: the memcpy on the queue thread).
  std::uint64_t device_ns() const;
  // Operations behind the event: dispatches, or transfer parts (a large Vulkan
  // transfer goes through the staging ring in several parts).
  std::size_t dispatch_count() const { return records_.size(); }
  void append(const Event& other);

 private:
  friend class Context;
  friend class Buffer;
  std::vector<std::shared_ptr<detail::DispatchRecord>> records_;
};

}  // namespace umwelt
