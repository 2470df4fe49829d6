#pragma once
// A Context is one device of one backend, with its in-order work queue.
//
// Threads: a Context, and everything made on it (buffers, tensors, events,
// networks, grids, maps), is used by one thread at a time; hand it to another
// thread only with a happens-before (a mutex, a join). Separate contexts are
// independent and may be created and used from parallel threads, on the same
// device or on different backends (creation and discover_devices() are
// serialised inside the library, because drivers such as PoCL do not allow
// concurrent discovery). Error objects and DeviceInfo are plain values.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "umwelt/buffer.hpp"
#include "umwelt/device.hpp"
#include "umwelt/event.hpp"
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
  // "alloc:3" makes the 3rd allocation of the context fail. Only in builds configured
  // with -DUMWELT_TEST_HOOKS=ON (fault_injection_enabled()); elsewhere a non-empty
  // value is an Error and UMWELT_FAIL is ignored.
  std::string fail;
};

// Whether this build has test fault injection (ContextOptions::fail, UMWELT_FAIL).
UMWELT_API bool fault_injection_enabled();

// Networks, grids and maps keep a reference to the Context they were made on,
// so a Context cannot be copied or moved: create it where it lives (or hold it
// in a std::unique_ptr / std::optional that is never reassigned while in use).
class UMWELT_API Context {
 public:
  explicit Context(const ContextOptions& options = {});
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  Backend backend() const;
  const DeviceInfo& device() const;
  // Why `auto` did not run on its first choice (each candidate that failed, in
  // order: Vulkan GPUs, OpenCL GPUs, then software devices when allowed, then
  // cpu); empty when the first choice started.
  const std::string& fallback_reason() const { return fallback_reason_; }
  std::uint32_t work_group_size() const;

  Buffer alloc(std::size_t bytes);
  Tensor tensor(DType dtype, Shape shape);
  std::uint64_t bytes_in_use() const;
  std::uint64_t memory_budget() const;

  void flush();   // start everything recorded so far, without waiting
  void finish();  // wait for everything submitted so far (async downloads have then written their host memory)

 private:
  // Internal: the kernel calls reach these through detail::Access (runtime/src/access.hpp).
  friend struct detail::Access;
  detail::BackendImpl& impl() const { return *impl_; }
  Event make_event(std::vector<std::shared_ptr<detail::DispatchRecord>> records) const;

  std::shared_ptr<detail::BackendImpl> impl_;
  std::string fallback_reason_;
};

}  // namespace umwelt
