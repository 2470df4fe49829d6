// The cpu backend: kernels are C++ functions (runtime/src/cpu/*.cpp) run by
// oneTBB inside a task arena of UMWELT_THREADS threads. Submission is
// asynchronous: one queue thread runs dispatches in order, so a caller can
// enqueue many before waiting, exactly as on the device backends.
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/version.h>
#include <tbb/task_arena.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <functional>
#include <new>
#include <optional>
#include <thread>

#include "../backend.hpp"
#include "../cgroup.hpp"
#include "umwelt/error.hpp"

namespace umwelt::detail {
namespace {

// Large buffers are mapped pages of their own and go back to the system when
// freed, as device memory would: through malloc, transient buffers of many MiB
// (map slabs, activations) raise glibc's mmap threshold and then stay in the heap
// as fragments (a 1 GiB map grid grew to 2 GB of RSS that way).
constexpr std::size_t kMappedBuffer = std::size_t{1} << 20;

struct CpuBuffer : BufferImpl {
  explicit CpuBuffer(std::size_t n) : mapped_bytes(n >= kMappedBuffer ? n : 0) {
    if (mapped_bytes) {
      void* p = ::mmap(nullptr, mapped_bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      data = p == MAP_FAILED ? nullptr : static_cast<unsigned char*>(p);  // page-aligned
    } else {
      // 64-byte alignment for full-width vector loads; a zero-size buffer still gets a pointer.
      data = static_cast<unsigned char*>(::operator new(n ? n : 64, std::align_val_t{64}, std::nothrow));
    }
    if (!data) throw Error(ErrorCode::out_of_memory, "cpu backend: host allocation of " + std::to_string(n) + " bytes failed");
  }
  ~CpuBuffer() override {
    if (mapped_bytes)
      ::munmap(data, mapped_bytes);
    else
      ::operator delete(data, std::align_val_t{64});
  }
  const std::size_t mapped_bytes;  // nonzero: data is an mmap of this size
  unsigned char* data = nullptr;
};

struct CpuRecord : DispatchRecord {
  std::mutex m;
  std::condition_variable cv;
  bool finished = false;
  std::string error;
  std::uint64_t ns = 0;

  void wait() override {
    std::unique_lock lock(m);
    cv.wait(lock, [&] { return finished; });
    if (!error.empty()) throw Error(ErrorCode::device_error, error);
  }
  bool done() override {
    std::lock_guard lock(m);
    return finished;
  }
  std::uint64_t device_ns() override { return ns; }
  // Called on the queue thread when the work ran.
  void finish(std::chrono::steady_clock::duration took) {
    std::lock_guard lock(m);
    ns = static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(took).count());
    finished = true;
    cv.notify_all();
  }
};

std::string cpu_model_name() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("model name", 0) == 0) {
      auto p = line.find(':');
      if (p != std::string::npos) return line.substr(p + 2);
    }
  return "host cpu";
}

DeviceInfo cpu_info() {
  DeviceInfo d;
  d.backend = Backend::cpu;
  d.index = 0;
  d.name = cpu_model_name();
  d.driver = "oneTBB " + std::to_string(TBB_VERSION_MAJOR) + "." + std::to_string(TBB_VERSION_MINOR) +
             ", kernels " + cpu::conv3d_tiled_isa();
  d.type = DeviceType::cpu;
  d.compute_units = static_cast<std::uint32_t>(tbb::info::default_concurrency());
  const HostMemory host = host_memory();
  d.global_memory = host.total;
  d.memory_source = host.source;
  d.max_allocation = d.global_memory;
  d.max_work_group = 1024;
  d.max_group_count = {0x7fffffffu, 0x7fffffffu, 0x7fffffffu};
  __builtin_cpu_init();
  d.subgroup_size = __builtin_cpu_supports("avx512f") ? 16 : __builtin_cpu_supports("avx2") ? 8 : 4;
  d.fp16 = false;
  d.software = false;
  return d;
}

class CpuBackend final : public BackendImpl {
 public:
  explicit CpuBackend(const BackendConfig& config)
      : arena_(config.threads > 0 ? config.threads : tbb::task_arena::automatic) {
    info_ = cpu_info();
    if (config.threads > 0) info_.compute_units = static_cast<std::uint32_t>(config.threads);
    work_group_size_ = choose_work_group_size(info_, config.work_group_size);
    worker_ = std::thread([this] { run_queue(); });
  }

  ~CpuBackend() override {
    {
      std::lock_guard lock(m_);
      stopping_ = true;
    }
    cv_.notify_all();
    worker_.join();
  }

  void prepare(const KernelFamily&) override {}  // compiled into the library

  std::shared_ptr<DispatchRecord> dispatch(const Launch& launch) override {
    auto rec = std::make_shared<CpuRecord>();
    std::vector<void*> ptrs;
    for (const auto& b : launch.buffers) ptrs.push_back(static_cast<CpuBuffer&>(*b).data);
    const std::uint32_t wg = work_group_size_;
    // The task owns copies of everything it needs, buffers included, so the
    // caller may drop its handles before the dispatch runs.
    auto task = [rec, launch = Launch(launch), ptrs = std::move(ptrs), wg, this]() mutable {
      const auto t0 = std::chrono::steady_clock::now();
      try {
        CpuCall call{ptrs.data(), launch.params.data(), launch.first, launch.first + launch.count, wg};
        arena_.execute([&] { launch.entry->cpu(call); });
      } catch (const std::exception& e) {
        rec->error = "cpu kernel `" + std::string(launch.entry->name) + "` failed: " + e.what();
      }
      // Buffers go before the record completes: a caller that waited and then
      // dropped its last handle sees the memory released (bytes_in_use).
      launch.buffers.clear();
      rec->finish(std::chrono::steady_clock::now() - t0);
    };
    enqueue(std::move(task));
    return rec;
  }

  void finish() override {
    std::unique_lock lock(m_);
    idle_cv_.wait(lock, [&] { return completed_ == submitted_; });
  }

  // Transfers are memcpys on the queue thread, so they are ordered with the
  // dispatches around them; the task holds the buffer until it ran.
  Records upload_async(const std::shared_ptr<BufferImpl>& b, std::size_t offset, const void* src,
                       std::size_t bytes) override {
    unsigned char* to = static_cast<CpuBuffer&>(*b).data + offset;
    return {copy_on_queue(b, to, src, bytes)};
  }
  Records download_async(const std::shared_ptr<BufferImpl>& b, std::size_t offset, void* dst,
                         std::size_t bytes) override {
    const unsigned char* from = static_cast<CpuBuffer&>(*b).data + offset;
    return {copy_on_queue(b, dst, from, bytes)};
  }
  void* map(BufferImpl& b) override {
    finish();
    return static_cast<CpuBuffer&>(b).data;
  }
  void unmap(BufferImpl&) override {}

 protected:
  std::shared_ptr<BufferImpl> allocate_device(std::size_t bytes) override { return std::make_shared<CpuBuffer>(bytes); }

 private:
  void enqueue(std::function<void()> task) {
    {
      std::lock_guard lock(m_);
      queue_.push_back(std::move(task));
      ++submitted_;
    }
    cv_.notify_all();
  }

  std::shared_ptr<DispatchRecord> copy_on_queue(std::shared_ptr<BufferImpl> keep, void* to, const void* from,
                                                std::size_t bytes) {
    auto rec = std::make_shared<CpuRecord>();
    enqueue([rec, keep = std::move(keep), to, from, bytes]() mutable {
      const auto t0 = std::chrono::steady_clock::now();
      std::memcpy(to, from, bytes);
      keep.reset();  // released before the waiter wakes, as for dispatches
      rec->finish(std::chrono::steady_clock::now() - t0);
    });
    return rec;
  }

  void run_queue() {
    while (true) {
      std::function<void()> task;
      {
        std::unique_lock lock(m_);
        cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
        if (queue_.empty()) return;  // stopping and drained
        task = std::move(queue_.front());
        queue_.pop_front();
      }
      task();
      task = nullptr;  // drop the task's buffers before reporting completion
      {
        std::lock_guard lock(m_);
        ++completed_;
      }
      idle_cv_.notify_all();
    }
  }

  tbb::task_arena arena_;
  std::mutex m_;
  std::condition_variable cv_, idle_cv_;
  std::deque<std::function<void()>> queue_;
  std::uint64_t submitted_ = 0, completed_ = 0;
  bool stopping_ = false;
  std::thread worker_;
};

}  // namespace

std::vector<DeviceInfo> cpu_devices() { return {cpu_info()}; }

}  // namespace umwelt::detail

namespace umwelt {
namespace {
// MemAvailable from /proc/meminfo (kB), or nullopt.
std::optional<std::uint64_t> mem_available() {
  std::ifstream f("/proc/meminfo");
  std::string key;
  std::uint64_t kb = 0;
  while (f >> key >> kb) {
    if (key == "MemAvailable:") return kb * 1024;
    f.ignore(64, '\n');
  }
  return std::nullopt;
}
}  // namespace

HostMemory host_memory() {
  std::string root;
#if UMWELT_TEST_HOOKS
  // Tests point the cgroup files at a fake tree (tests/CMakeLists.txt, cli.devices_cgroup).
  if (const char* r = std::getenv("UMWELT_TEST_CGROUP_ROOT")) root = r;
#endif
  const detail::CgroupMemory cg = detail::read_cgroup_memory(root);
  HostMemory m;
  m.total = std::uint64_t(::sysconf(_SC_PHYS_PAGES)) * std::uint64_t(::sysconf(_SC_PAGESIZE));
  m.source = "physical memory";
  if (cg.limit && *cg.limit < m.total) {
    m.total = *cg.limit;
    m.source = cg.source;
  }
  m.available = std::min(m.total, mem_available().value_or(m.total));
  if (cg.limit) {
    const std::uint64_t used = cg.usage.value_or(0);
    m.available = std::min(m.available, *cg.limit > used ? *cg.limit - used : 0);
  }
  return m;
}

}  // namespace umwelt

namespace umwelt::detail {

std::shared_ptr<BackendImpl> make_cpu_backend(const BackendConfig& config) {
  if (config.device_index != 0)
    throw Error(ErrorCode::backend_unavailable,
                "cpu backend has one device, index " + std::to_string(config.device_index) + " does not exist");
  return std::make_shared<CpuBackend>(config);
}

}  // namespace umwelt::detail
