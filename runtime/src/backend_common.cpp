// Parts of every backend that do not depend on the driver: limits, budgets,
// fault injection, blocking transfers, work-group choice, logging.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "backend.hpp"
#include "umwelt/error.hpp"

namespace umwelt::detail {

BufferImpl::~BufferImpl() {
  if (owner) owner->release_bytes(bytes);
}

bool FaultPlan::backend_fails(Backend b) const {
  for (const auto& s : failing_backends)
    if (s == to_string(b)) return true;
  return false;
}

bool FaultPlan::kernel_fails(Backend b, std::string_view family) const {
  const std::string want = std::string(to_string(b)) + ":" + std::string(family);
  for (const auto& s : failing_kernels)
    if (s == want) return true;
  return false;
}

std::shared_ptr<BufferImpl> BackendImpl::allocate(std::size_t bytes) {
  const std::string what = std::to_string(bytes) + "-byte buffer on " + std::string(to_string(info_.backend)) +
                           " device `" + info_.name + "`";
  const std::uint64_t n = ++allocations_;
  if (faults_.fail_allocation != 0 && n == faults_.fail_allocation)
    throw Error(ErrorCode::out_of_memory, "cannot allocate " + what + ": allocation " + std::to_string(n) +
                                              " fails by test fault injection (UMWELT_FAIL=alloc:" +
                                              std::to_string(n) + ")");
  if (bytes > info_.max_allocation)
    throw Error(ErrorCode::out_of_memory, "cannot allocate " + what + ": larger than the device's maximum buffer of " +
                                              std::to_string(info_.max_allocation) + " bytes");
  if (!try_charge(bytes))
    throw Error(ErrorCode::out_of_memory, "cannot allocate " + what + ": " + std::to_string(in_use_.load()) +
                                              " bytes already in use and the memory budget is " +
                                              std::to_string(budget_) + " bytes (UMWELT_MEMORY_BUDGET)");
  std::shared_ptr<BufferImpl> b;
  try {
    b = allocate_device(bytes);
  } catch (...) {
    in_use_ -= bytes;
    throw;
  }
  b->bytes = bytes;
  b->owner = shared_from_this();
  return b;
}

bool BackendImpl::try_charge(std::size_t bytes) {
  const std::uint64_t used = in_use_.fetch_add(bytes) + bytes;
  if (budget_ != 0 && used > budget_) {
    in_use_ -= bytes;
    return false;
  }
  return true;
}

std::uint64_t BackendImpl::budget_room() const {
  const std::uint64_t used = in_use_.load();
  if (budget_ == 0) return UINT64_MAX;
  return budget_ > used ? budget_ - used : 0;
}

void BackendImpl::upload(const std::shared_ptr<BufferImpl>& b, std::size_t offset, const void* src, std::size_t bytes) {
  for (const auto& r : upload_async(b, offset, src, bytes)) r->wait();
}

void BackendImpl::download(const std::shared_ptr<BufferImpl>& b, std::size_t offset, void* dst, std::size_t bytes) {
  for (const auto& r : download_async(b, offset, dst, bytes)) r->wait();
}

void cap_to_host_memory(DeviceInfo& info) {
  if (info.type != DeviceType::cpu && info.type != DeviceType::integrated_gpu) return;
  const HostMemory host = host_memory();
  if (host.total < info.global_memory) {
    info.global_memory = host.total;
    info.max_allocation = std::min(info.max_allocation, host.total);
    info.memory_source = "host memory: " + host.source;
  } else {
    info.memory_source = "driver, within host memory (" + host.source + ")";
  }
}

std::uint32_t choose_work_group_size(const DeviceInfo& info, std::uint32_t requested) {
  if (requested != 0) {
    if ((requested & (requested - 1)) != 0 || requested < 8)
      throw Error(ErrorCode::invalid_argument,
                  "work-group size " + std::to_string(requested) + " must be a power of two >= 8");
    if (requested > info.max_work_group)
      throw Error(ErrorCode::invalid_argument, "work-group size " + std::to_string(requested) + " exceeds device `" +
                                                   info.name + "` maximum of " + std::to_string(info.max_work_group));
    return requested;
  }
  std::uint32_t wg = 256;
  while (wg > info.max_work_group && wg > 8) wg /= 2;
  return wg;
}

void log_info(const std::string& line) {
  const char* level = std::getenv("UMWELT_LOG");
  if (level && std::string(level) == "quiet") return;
  std::fprintf(stderr, "umwelt: %s\n", line.c_str());
}

}  // namespace umwelt::detail
