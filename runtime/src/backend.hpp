#pragma once
// The interface every backend implements. Nothing outside runtime/src sees it.
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "registry.hpp"
#include "umwelt/context.hpp"
#include "umwelt/device.hpp"

namespace umwelt::detail {

class BackendImpl;

struct BufferImpl {
  virtual ~BufferImpl();
  std::size_t bytes = 0;
  std::shared_ptr<BackendImpl> owner;  // keeps the device alive while buffers exist
};

// One dispatch in flight. Backends derive from it.
struct DispatchRecord {
  virtual ~DispatchRecord() = default;
  virtual void wait() = 0;
  virtual bool done() = 0;
  virtual std::uint64_t device_ns() = 0;  // valid after wait()
};

// One dispatch: an entry point, its buffers (in entry order), its parameter
// struct (starting with base, items), and the items of this dispatch.
struct Launch {
  const KernelEntry* entry = nullptr;
  std::vector<std::shared_ptr<BufferImpl>> buffers;
  std::vector<std::byte> params;  // the entry's parameter struct
  std::uint32_t first = 0;        // == params.base
  std::uint32_t count = 0;        // items in this dispatch, a multiple of the work-group size unless last
};

// Fault injection parsed from ContextOptions::fail / UMWELT_FAIL.
struct FaultPlan {
  std::vector<std::string> failing_backends;  // "opencl"
  std::vector<std::string> failing_kernels;   // "vulkan:reduce"
  std::uint64_t fail_allocation = 0;          // 1-based; 0 = never
  bool backend_fails(Backend b) const;
  bool kernel_fails(Backend b, std::string_view family) const;
};

struct BackendConfig {
  int device_index = 0;
  int threads = 0;
  std::uint32_t work_group_size = 0;
  std::string cache_dir;
  FaultPlan faults;
};

class BackendImpl : public std::enable_shared_from_this<BackendImpl> {
 public:
  virtual ~BackendImpl() = default;
  const DeviceInfo& info() const { return info_; }
  std::uint32_t work_group_size() const { return work_group_size_; }

  // Builds every entry of a family for this device; throws Error(kernel_build).
  virtual void prepare(const KernelFamily& family) = 0;
  // Enqueues one dispatch; returns at once.
  virtual std::shared_ptr<DispatchRecord> dispatch(const Launch& launch) = 0;
  virtual void flush() {}
  virtual void finish() = 0;

  // Allocation with the runtime's own limits checked first (device maximum,
  // budget, injected failure); backends implement allocate_device().
  std::shared_ptr<BufferImpl> allocate(std::size_t bytes);
  // Transfers between host memory and a buffer (range checked, bytes > 0),
  // queued in order with the dispatches: after earlier work, before later work.
  // They return at once; the host memory stays valid (and, for an upload,
  // unchanged) until every returned record completed. A download has written
  // `dst` once a record's wait() returned or done() returned true, or finish()
  // returned. The backend keeps `b` alive until the transfer ran.
  using Records = std::vector<std::shared_ptr<DispatchRecord>>;
  virtual Records upload_async(const std::shared_ptr<BufferImpl>& b, std::size_t offset, const void* src,
                               std::size_t bytes) = 0;
  virtual Records download_async(const std::shared_ptr<BufferImpl>& b, std::size_t offset, void* dst,
                                 std::size_t bytes) = 0;
  // Blocking transfers: ordered after all earlier work, return when done. By
  // default the queued transfer, waited for (not a whole-queue finish).
  virtual void upload(const std::shared_ptr<BufferImpl>& b, std::size_t offset, const void* src, std::size_t bytes);
  virtual void download(const std::shared_ptr<BufferImpl>& b, std::size_t offset, void* dst, std::size_t bytes);
  virtual void* map(BufferImpl& b) = 0;
  virtual void unmap(BufferImpl& b) = 0;

  std::uint64_t bytes_in_use() const { return in_use_.load(); }
  std::uint64_t budget() const { return budget_; }
  void set_budget(std::uint64_t bytes) { budget_ = bytes; }
  void set_faults(const FaultPlan& f) { faults_ = f; }
  void release_bytes(std::size_t bytes) { in_use_ -= bytes; }
  // Counts memory a backend holds for itself (the Vulkan staging ring) as in
  // use; false, counting nothing, where that would pass the budget.
  bool try_charge(std::size_t bytes);
  // Bytes the budget still allows (the largest value where it is unlimited).
  std::uint64_t budget_room() const;
  // Called once the budget is set: takes what queued transfers need at the
  // least (the Vulkan staging ring), so that later allocations cannot starve
  // them; throws Error(out_of_memory) where the budget cannot hold it.
  virtual void reserve_transfer_memory() {}

 protected:
  virtual std::shared_ptr<BufferImpl> allocate_device(std::size_t bytes) = 0;
  DeviceInfo info_;
  std::uint32_t work_group_size_ = 64;

 private:
  std::atomic<std::uint64_t> in_use_{0};
  std::atomic<std::uint64_t> allocations_{0};
  std::uint64_t budget_ = 0;
  FaultPlan faults_;
};

// A device whose memory is the host's (a CPU device, an integrated GPU) has no
// more than the host's, cgroup limit included, whatever its driver reports.
void cap_to_host_memory(DeviceInfo& info);

// Picks the work-group size: the override if any (checked), else min(256, device max).
std::uint32_t choose_work_group_size(const DeviceInfo& info, std::uint32_t requested);

// Factories: each throws Error(backend_unavailable) with the reason.
std::shared_ptr<BackendImpl> make_cpu_backend(const BackendConfig& config);
std::vector<DeviceInfo> cpu_devices();
#if UMWELT_HAVE_OPENCL
std::shared_ptr<BackendImpl> make_opencl_backend(const BackendConfig& config);
std::vector<DeviceInfo> opencl_devices();  // throws Error(backend_unavailable) with the reason
#endif
#if UMWELT_HAVE_VULKAN
std::shared_ptr<BackendImpl> make_vulkan_backend(const BackendConfig& config);
std::vector<DeviceInfo> vulkan_devices();
#endif

// Log one line to stderr (UMWELT_LOG=quiet silences info lines).
void log_info(const std::string& line);

}  // namespace umwelt::detail
