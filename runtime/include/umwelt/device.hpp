#pragma once
// Backends, devices and their limits.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "umwelt/export.hpp"

namespace umwelt {

enum class Backend { cpu, opencl, vulkan };

UMWELT_API std::string_view to_string(Backend b);
// Parses "cpu", "opencl" or "vulkan"; nullopt for anything else.
UMWELT_API std::optional<Backend> parse_backend(std::string_view name);

enum class DeviceType { cpu, integrated_gpu, discrete_gpu, other };
UMWELT_API std::string_view to_string(DeviceType t);

// What the runtime knows about one device, read from the driver once.
struct DeviceInfo {
  Backend backend = Backend::cpu;
  int index = 0;                    // position among this backend's devices
  std::string name;
  std::string driver;               // driver / platform version string
  DeviceType type = DeviceType::cpu;
  std::uint32_t compute_units = 0;
  std::uint64_t global_memory = 0;  // bytes
  std::string memory_source;        // where global_memory comes from (cpu: physical memory or a cgroup limit)
  std::uint64_t max_allocation = 0; // largest single buffer, bytes
  std::uint32_t max_work_group = 0; // invocations per work-group
  std::array<std::uint32_t, 3> max_group_count{};  // work-groups per dimension per dispatch
  std::uint32_t subgroup_size = 0;  // 0 when the device does not report one
  bool fp16 = false;
  bool software = false;            // runs on the host CPU (PoCL, lavapipe); `auto` skips these

  bool is_gpu() const { return type == DeviceType::integrated_gpu || type == DeviceType::discrete_gpu; }
};

// One backend as discovery saw it: its devices, or why there are none.
struct BackendReport {
  Backend backend = Backend::cpu;
  bool compiled_in = true;
  std::vector<DeviceInfo> devices;
  std::string unavailable_reason;  // empty when devices were found
};

// Finds every backend and device on this machine. Never throws: a backend
// that cannot start is reported with its reason.
UMWELT_API std::vector<BackendReport> discover_devices();

// The host memory this process may use: physical memory, or its cgroup's memory
// limit (v1 or v2, the smallest from its cgroup up) when that is smaller. The cpu
// device reports `total` as its memory.
struct HostMemory {
  std::uint64_t total = 0;      // bytes
  std::uint64_t available = 0;  // what can be allocated now: MemAvailable, within the cgroup's limit less its usage
  std::string source;           // "physical memory" or "cgroup v2 /sys/fs/cgroup/.../memory.max"
};
UMWELT_API HostMemory host_memory();

}  // namespace umwelt
