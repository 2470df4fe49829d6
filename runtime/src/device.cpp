#include "umwelt/device.hpp"

#include "backend.hpp"
#include "driver_lock.hpp"
#include "umwelt/error.hpp"

namespace umwelt {

std::string_view to_string(Backend b) {
  switch (b) {
    case Backend::cpu: return "cpu";
    case Backend::opencl: return "opencl";
    case Backend::vulkan: return "vulkan";
  }
  return "?";
}

std::optional<Backend> parse_backend(std::string_view name) {
  if (name == "cpu") return Backend::cpu;
  if (name == "opencl") return Backend::opencl;
  if (name == "vulkan") return Backend::vulkan;
  return std::nullopt;
}

std::string_view to_string(DeviceType t) {
  switch (t) {
    case DeviceType::cpu: return "cpu";
    case DeviceType::integrated_gpu: return "integrated-gpu";
    case DeviceType::discrete_gpu: return "discrete-gpu";
    case DeviceType::other: return "other";
  }
  return "?";
}

namespace {
template <class F>
BackendReport report(Backend b, F&& list) {
  BackendReport r;
  r.backend = b;
  try {
    r.devices = list();
    if (r.devices.empty()) r.unavailable_reason = "the driver reports no devices";
  } catch (const Error& e) {
    r.unavailable_reason = e.what();
  }
  return r;
}
}  // namespace

namespace detail {
std::recursive_mutex& driver_lock() {
  static std::recursive_mutex m;
  return m;
}
}  // namespace detail

std::vector<BackendReport> discover_devices() {
  const std::lock_guard<std::recursive_mutex> lock(detail::driver_lock());
  std::vector<BackendReport> out;
  out.push_back(report(Backend::cpu, detail::cpu_devices));
#if UMWELT_HAVE_OPENCL
  out.push_back(report(Backend::opencl, detail::opencl_devices));
#else
  out.push_back({Backend::opencl, false, {}, "this build of umwelt has no OpenCL support (UMWELT_WITH_OPENCL=OFF)"});
#endif
#if UMWELT_HAVE_VULKAN
  out.push_back(report(Backend::vulkan, detail::vulkan_devices));
#else
  out.push_back({Backend::vulkan, false, {}, "this build of umwelt has no Vulkan support (UMWELT_WITH_VULKAN=OFF)"});
#endif
  return out;
}

}  // namespace umwelt
