#pragma once
// A Context is one device of one backend, with its in-order work queue.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "umwelt/buffer.hpp"
#include "umwelt/device.hpp"
#include "umwelt/export.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt {
namespace detail {
class BackendImpl;
struct DispatchRecord;
struct Access;
}  // namespace detail

// How a context is chosen and set up. Empty / zero fields take the environment
// variable named in the comment, then the default.
struct ContextOptions {
  std::string backend;               // auto|cpu|opencl|vulkan (UMWELT_BACKEND; default auto)
  int device_index = -1;             // among an explicit backend's devices (UMWELT_DEVICE; default 0); auto picks its own
  bool allow_software_devices = false;  // let auto pick PoCL/lavapipe (UMWELT_AUTO_SOFTWARE=1)
  std::uint64_t memory_budget = 0;   // bytes this context may hold (UMWELT_MEMORY_BUDGET; default: device memory)
  int threads = 0;                   // cpu backend threads (UMWELT_THREADS; default all cores)
  std::uint32_t work_group_size = 0; // power of two (UMWELT_WORK_GROUP; default per device)
  std::string cache_dir;             // kernel caches (UMWELT_CACHE_DIR; default $XDG_CACHE_HOME/umwelt)
  // Test-only fault injection (UMWELT_FAIL), comma separated: "opencl" makes that backend
  // fail to start, "vulkan:reduce" makes that kernel family fail to build there,
  // "alloc:3" makes the 3rd allocation of the context fail.
  std::string fail;
};

// Completion and timing of submitted work. Cheap to copy.
class UMWELT_API Event {
 public:
  Event() = default;
  void wait() const;
  bool done() const;
  // Device time of the dispatches behind this event, in nanoseconds (waits first).
  // OpenCL profiling events, Vulkan timestamp queries, or the CPU clock.
  std::uint64_t device_ns() const;
  std::size_t dispatch_count() const { return records_.size(); }
  void append(const Event& other);

 private:
  friend class Context;
  std::vector<std::shared_ptr<detail::DispatchRecord>> records_;
};

class UMWELT_API Context {
 public:
  explicit Context(const ContextOptions& options = {});
  ~Context();
  Context(Context&&) noexcept;
  Context& operator=(Context&&) noexcept;

  Backend backend() const;
  const DeviceInfo& device() const;
  // Why `auto` ran on cpu instead of the device it chose; empty otherwise.
  const std::string& fallback_reason() const { return fallback_reason_; }
  std::uint32_t work_group_size() const;

  Buffer alloc(std::size_t bytes);
  Tensor tensor(DType dtype, Shape shape);
  std::uint64_t bytes_in_use() const;
  std::uint64_t memory_budget() const;

  void flush();   // start everything recorded so far, without waiting
  void finish();  // wait for everything submitted so far

 private:
  // Internal: the kernel calls reach these through detail::Access (runtime/src/access.hpp).
  friend struct detail::Access;
  detail::BackendImpl& impl() const { return *impl_; }
  Event make_event(std::vector<std::shared_ptr<detail::DispatchRecord>> records) const;

  std::shared_ptr<detail::BackendImpl> impl_;
  std::string fallback_reason_;
};

}  // namespace umwelt
