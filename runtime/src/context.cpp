// Context creation: backend choice, fallback to cpu, and the Buffer/Event handles.
#include "umwelt/context.hpp"

#include <charconv>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <sstream>

#include "backend.hpp"
#include "driver_lock.hpp"
#include "umwelt/error.hpp"

namespace umwelt {
namespace {
using detail::BackendImpl;

[[noreturn]] void fail_option(const std::string& what, const std::string& value) {
  throw Error(ErrorCode::invalid_argument, what + " = " + value + " is out of range");
}

std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return (v && *v) ? std::string(v) : fallback;
}

// A whole decimal number in [lo, hi]: no sign, no spaces, no suffix, no wrap-around
// (std::stoull would take "-5" as 2^64 - 5).
std::uint64_t parse_u64(const std::string& text, const char* what, std::uint64_t lo = 0,
                        std::uint64_t hi = std::numeric_limits<std::uint64_t>::max()) {
  std::uint64_t v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec == std::errc::invalid_argument || r.ptr != text.data() + text.size())
    throw Error(ErrorCode::invalid_argument, std::string(what) + ": `" + text + "` is not a non-negative integer");
  if (r.ec == std::errc::result_out_of_range || v < lo || v > hi)
    throw Error(ErrorCode::invalid_argument, std::string(what) + ": `" + text + "` is outside [" + std::to_string(lo) +
                                                 ", " + std::to_string(hi) + "]");
  return v;
}

#if UMWELT_TEST_HOOKS
detail::FaultPlan parse_faults(const std::string& spec) {
  detail::FaultPlan plan;
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    if (item.rfind("alloc:", 0) == 0) {
      plan.fail_allocation = parse_u64(item.substr(6), "UMWELT_FAIL alloc", 1);
    } else if (item.find(':') != std::string::npos) {
      plan.failing_kernels.push_back(item);
    } else if (parse_backend(item)) {
      plan.failing_backends.push_back(item);
    } else {
      throw Error(ErrorCode::invalid_argument, "UMWELT_FAIL: `" + item + "` is not a backend, backend:family or alloc:N");
    }
  }
  return plan;
}
#endif

std::shared_ptr<BackendImpl> start_backend(Backend b, const detail::BackendConfig& config) {
  if (config.faults.backend_fails(b))
    throw Error(ErrorCode::backend_unavailable,
                std::string(to_string(b)) + " backend fails to start by test fault injection (UMWELT_FAIL)");
  std::shared_ptr<BackendImpl> impl;
  switch (b) {
    case Backend::cpu: impl = detail::make_cpu_backend(config); break;
    case Backend::opencl:
#if UMWELT_HAVE_OPENCL
      impl = detail::make_opencl_backend(config);
#else
      throw Error(ErrorCode::backend_unavailable, "this build of umwelt has no OpenCL support");
#endif
      break;
    case Backend::vulkan:
#if UMWELT_HAVE_VULKAN
      impl = detail::make_vulkan_backend(config);
#else
      throw Error(ErrorCode::backend_unavailable, "this build of umwelt has no Vulkan support");
#endif
      break;
  }
  // Every family is built now, so a device that cannot run one of them is
  // rejected before any buffer exists (no mid-pipeline backend switch).
  for (const auto& family : detail::kernel_families()) {
    if (config.faults.kernel_fails(b, family.name))
      throw Error(ErrorCode::kernel_build, "cannot build kernel family `" + std::string(family.name) + "` for " +
                                               std::string(to_string(b)) + " device `" + impl->info().name +
                                               "`: failure injected by test fault injection (UMWELT_FAIL)");
    impl->prepare(family);
  }
  return impl;
}

// The devices `auto` tries, in order: GPUs through Vulkan, then GPUs through
// OpenCL; then, only when allowed, software devices in the same order. The first
// that starts and builds every family wins; cpu when none does (or there is none).
struct AutoChoice {
  Backend backend;
  int device_index;
};
std::vector<AutoChoice> auto_candidates(bool allow_software) {
  const auto reports = discover_devices();
  std::vector<AutoChoice> out;
  for (bool software : {false, true}) {
    if (software && !allow_software) break;
    for (Backend b : {Backend::vulkan, Backend::opencl})
      for (const auto& report : reports)
        if (report.backend == b)
          for (const auto& d : report.devices)
            if (software ? d.software : d.is_gpu()) out.push_back({b, d.index});
  }
  return out;
}
}  // namespace

Context::Context(const ContextOptions& options) {
  const std::lock_guard<std::recursive_mutex> lock(detail::driver_lock());
  detail::BackendConfig config;
  const std::string requested = options.backend.empty() ? env_or("UMWELT_BACKEND", "auto") : options.backend;
  if (options.device_index < -1) fail_option("ContextOptions::device_index", std::to_string(options.device_index));
  if (options.threads < 0) fail_option("ContextOptions::threads", std::to_string(options.threads));
  config.device_index = options.device_index >= 0
                            ? options.device_index
                            : static_cast<int>(parse_u64(env_or("UMWELT_DEVICE", "0"), "UMWELT_DEVICE", 0, 1023));
  // 0: every core
  config.threads = options.threads > 0
                       ? options.threads
                       : static_cast<int>(parse_u64(env_or("UMWELT_THREADS", "0"), "UMWELT_THREADS", 0, 4096));
  // 0: the device's default; a power of two (checked by the backend)
  config.work_group_size =
      options.work_group_size != 0
          ? options.work_group_size
          : static_cast<std::uint32_t>(parse_u64(env_or("UMWELT_WORK_GROUP", "0"), "UMWELT_WORK_GROUP", 0, 65536));
  config.cache_dir = options.cache_dir;
#if UMWELT_TEST_HOOKS
  config.faults = parse_faults(options.fail.empty() ? env_or("UMWELT_FAIL", "") : options.fail);
#else
  // A production build has no fault injection: UMWELT_FAIL is ignored (`umwelt devices`
  // says so), and asking for it in code is an error rather than a silent no-op.
  if (!options.fail.empty())
    throw Error(ErrorCode::invalid_argument, "ContextOptions::fail (UMWELT_FAIL) `" + options.fail +
                                                 "`: this build has no fault injection (configure with "
                                                 "-DUMWELT_TEST_HOOKS=ON)");
#endif
  const bool allow_software = options.allow_software_devices || env_or("UMWELT_AUTO_SOFTWARE", "0") == "1";

  if (requested == "auto") {
    for (const AutoChoice& choice : auto_candidates(allow_software)) {
      detail::BackendConfig device_config = config;
      device_config.device_index = choice.device_index;
      try {
        impl_ = start_backend(choice.backend, device_config);
        break;
      } catch (const Error& e) {
        fallback_reason_ += (fallback_reason_.empty() ? "" : "; ") + std::string(e.what());
        detail::log_info("auto: " + std::string(to_string(choice.backend)) + " device " +
                         std::to_string(choice.device_index) + " is unusable: " + e.what());
      }
    }
    if (!impl_ && !fallback_reason_.empty()) detail::log_info("auto: running everything on cpu");
    config.device_index = 0;  // the cpu backend has one device
    if (!impl_) impl_ = start_backend(Backend::cpu, config);
  } else if (auto b = parse_backend(requested)) {
    try {
      impl_ = start_backend(*b, config);
    } catch (const Error& e) {
      throw Error(e.code(), "UMWELT_BACKEND=" + requested + ": " + e.what());
    }
  } else {
    throw Error(ErrorCode::invalid_argument,
                "backend `" + requested + "` is not one of auto, cpu, opencl, vulkan (UMWELT_BACKEND)");
  }

  const std::string budget_env = env_or("UMWELT_MEMORY_BUDGET", "");
  std::uint64_t budget = options.memory_budget;
  if (budget == 0 && !budget_env.empty()) budget = parse_u64(budget_env, "UMWELT_MEMORY_BUDGET", 1);
  if (budget == 0) budget = impl_->info().global_memory;
  impl_->set_budget(budget);
  impl_->reserve_transfer_memory();
  impl_->set_faults(config.faults);
}

Context::~Context() {
  if (impl_) {
    try {
      impl_->finish();
    } catch (...) {
      // a destructor must not throw; the failure was already reported by the dispatch that caused it
    }
  }
}
bool fault_injection_enabled() { return UMWELT_TEST_HOOKS != 0; }

Backend Context::backend() const { return impl_->info().backend; }
const DeviceInfo& Context::device() const { return impl_->info(); }
std::uint32_t Context::work_group_size() const { return impl_->work_group_size(); }
Buffer Context::alloc(std::size_t bytes) { return Buffer(impl_->allocate(bytes)); }
Tensor Context::tensor(DType dtype, Shape shape) {
  std::size_t bytes = 0;
  if (__builtin_mul_overflow(checked_numel(shape), dtype_size(dtype), &bytes))
    throw Error(ErrorCode::invalid_argument, "tensor " + to_string(shape) + " is larger than 2^64 bytes");
  return Tensor(alloc(bytes), dtype, std::move(shape));
}
std::uint64_t Context::bytes_in_use() const { return impl_->bytes_in_use(); }
std::uint64_t Context::memory_budget() const { return impl_->budget(); }
void Context::flush() { impl_->flush(); }
void Context::finish() { impl_->finish(); }

Event Context::make_event(std::vector<std::shared_ptr<detail::DispatchRecord>> records) const {
  Event e;
  e.records_ = std::move(records);
  return e;
}

// ---- Event ----------------------------------------------------------------
void Event::wait() const {
  for (const auto& r : records_) r->wait();
}
bool Event::done() const {
  for (const auto& r : records_)
    if (!r->done()) return false;
  return true;
}
std::uint64_t Event::device_ns() const {
  std::uint64_t total = 0;
  for (const auto& r : records_) {
    r->wait();
    total += r->device_ns();
  }
  return total;
}
void Event::append(const Event& other) { records_.insert(records_.end(), other.records_.begin(), other.records_.end()); }

// ---- Buffer ---------------------------------------------------------------
namespace {
void check_range(const detail::BufferImpl* b, std::size_t offset, std::size_t bytes, const char* what) {
  if (!b) throw Error(ErrorCode::invalid_argument, std::string(what) + " on an empty Buffer handle");
  if (offset > b->bytes || bytes > b->bytes - offset)
    throw Error(ErrorCode::invalid_argument, std::string(what) + " of " + std::to_string(bytes) + " bytes at offset " +
                                                 std::to_string(offset) + " is outside the " +
                                                 std::to_string(b->bytes) + "-byte buffer");
}
void check_host(const void* p, std::size_t bytes, const char* what) {
  if (!p && bytes)
    throw Error(ErrorCode::invalid_argument, std::string(what) + " of " + std::to_string(bytes) +
                                                 " bytes: the host pointer is null");
}
}  // namespace

std::size_t Buffer::bytes() const { return impl_ ? impl_->bytes : 0; }

void Buffer::upload(const void* src, std::size_t bytes, std::size_t offset) const {
  check_range(impl_.get(), offset, bytes, "upload");
  check_host(src, bytes, "upload");
  if (bytes) impl_->owner->upload(impl_, offset, src, bytes);
}

void Buffer::download(void* dst, std::size_t bytes, std::size_t offset) const {
  check_range(impl_.get(), offset, bytes, "download");
  check_host(dst, bytes, "download");
  if (bytes) impl_->owner->download(impl_, offset, dst, bytes);
}

Event Buffer::upload_async(const void* src, std::size_t bytes, std::size_t offset) const {
  check_range(impl_.get(), offset, bytes, "upload_async");
  check_host(src, bytes, "upload_async");
  Event e;
  if (bytes) e.records_ = impl_->owner->upload_async(impl_, offset, src, bytes);
  return e;
}

Event Buffer::download_async(void* dst, std::size_t bytes, std::size_t offset) const {
  check_range(impl_.get(), offset, bytes, "download_async");
  check_host(dst, bytes, "download_async");
  Event e;
  if (bytes) e.records_ = impl_->owner->download_async(impl_, offset, dst, bytes);
  return e;
}

Mapping Buffer::map() const {
  check_range(impl_.get(), 0, 0, "map");
  void* p = impl_->owner->map(*impl_);
  return Mapping(impl_, p, impl_->bytes);
}

Mapping::Mapping(Mapping&& other) noexcept
    : impl_(std::move(other.impl_)), data_(other.data_), bytes_(other.bytes_) {
  other.data_ = nullptr;
}

Mapping::~Mapping() {
  if (impl_) impl_->owner->unmap(*impl_);
}

}  // namespace umwelt
