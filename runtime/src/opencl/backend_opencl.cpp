// The opencl backend: kernels/*.cl (embedded, includes resolved at build time)
// built at run time for the chosen device, with program binaries cached on disk
// keyed by platform, device, driver version, source hash and build options.
#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>

#include <cstring>
#include <map>
#include <sstream>

#include "../backend.hpp"
#include "../cache.hpp"
#include "../embedded.hpp"
#include "umwelt/error.hpp"

namespace umwelt::detail {
namespace {

const char* cl_error_name(cl_int e) {
  switch (e) {
    case CL_SUCCESS: return "CL_SUCCESS";
    case CL_DEVICE_NOT_FOUND: return "CL_DEVICE_NOT_FOUND";
    case CL_DEVICE_NOT_AVAILABLE: return "CL_DEVICE_NOT_AVAILABLE";
    case CL_COMPILER_NOT_AVAILABLE: return "CL_COMPILER_NOT_AVAILABLE";
    case CL_MEM_OBJECT_ALLOCATION_FAILURE: return "CL_MEM_OBJECT_ALLOCATION_FAILURE";
    case CL_OUT_OF_RESOURCES: return "CL_OUT_OF_RESOURCES";
    case CL_OUT_OF_HOST_MEMORY: return "CL_OUT_OF_HOST_MEMORY";
    case CL_BUILD_PROGRAM_FAILURE: return "CL_BUILD_PROGRAM_FAILURE";
    case CL_INVALID_VALUE: return "CL_INVALID_VALUE";
    case CL_INVALID_BINARY: return "CL_INVALID_BINARY";
    case CL_INVALID_BUFFER_SIZE: return "CL_INVALID_BUFFER_SIZE";
    case CL_INVALID_KERNEL_ARGS: return "CL_INVALID_KERNEL_ARGS";
    case CL_INVALID_WORK_GROUP_SIZE: return "CL_INVALID_WORK_GROUP_SIZE";
    case CL_INVALID_ARG_SIZE: return "CL_INVALID_ARG_SIZE";
    case -1001: return "CL_PLATFORM_NOT_FOUND_KHR";
    default: return "OpenCL error";
  }
}

std::string cl_error(const std::string& what, cl_int e) {
  return what + ": " + cl_error_name(e) + " (" + std::to_string(e) + ")";
}

void check(cl_int e, const std::string& what, ErrorCode code = ErrorCode::device_error) {
  if (e != CL_SUCCESS) throw Error(e == CL_MEM_OBJECT_ALLOCATION_FAILURE ? ErrorCode::out_of_memory : code, cl_error(what, e));
}

std::string device_string(cl_device_id d, cl_device_info what) {
  std::size_t n = 0;
  clGetDeviceInfo(d, what, 0, nullptr, &n);
  std::string s(n, '\0');
  clGetDeviceInfo(d, what, n, s.data(), nullptr);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

std::string platform_string(cl_platform_id p, cl_platform_info what) {
  std::size_t n = 0;
  clGetPlatformInfo(p, what, 0, nullptr, &n);
  std::string s(n, '\0');
  clGetPlatformInfo(p, what, n, s.data(), nullptr);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

template <class T>
T device_value(cl_device_id d, cl_device_info what) {
  T v{};
  clGetDeviceInfo(d, what, sizeof v, &v, nullptr);
  return v;
}

struct ClDevice {
  cl_platform_id platform;
  cl_device_id device;
  DeviceInfo info;
};

// Every device of every platform, in a stable order; throws with the reason
// when there is none.
std::vector<ClDevice> enumerate() {
  cl_uint n = 0;
  cl_int e = clGetPlatformIDs(0, nullptr, &n);
  if (e == -1001 || (e == CL_SUCCESS && n == 0))
    throw Error(ErrorCode::backend_unavailable,
                "no OpenCL platform: the ICD loader found no driver (none in /etc/OpenCL/vendors or "
                "$OCL_ICD_VENDORS; install pocl-opencl-icd or a GPU driver)");
  check(e, "clGetPlatformIDs", ErrorCode::backend_unavailable);
  std::vector<cl_platform_id> platforms(n);
  clGetPlatformIDs(n, platforms.data(), nullptr);
  std::vector<ClDevice> out;
  for (cl_platform_id p : platforms) {
    cl_uint nd = 0;
    if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &nd) != CL_SUCCESS || nd == 0) continue;
    std::vector<cl_device_id> devs(nd);
    clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, nd, devs.data(), nullptr);
    for (cl_device_id d : devs) {
      DeviceInfo i;
      i.backend = Backend::opencl;
      i.index = static_cast<int>(out.size());
      i.name = device_string(d, CL_DEVICE_NAME);
      i.driver = platform_string(p, CL_PLATFORM_NAME) + " " + device_string(d, CL_DRIVER_VERSION) + ", " +
                 device_string(d, CL_DEVICE_VERSION);
      const auto type = device_value<cl_device_type>(d, CL_DEVICE_TYPE);
      const bool unified = device_value<cl_bool>(d, CL_DEVICE_HOST_UNIFIED_MEMORY) == CL_TRUE;
      i.type = (type & CL_DEVICE_TYPE_GPU) ? (unified ? DeviceType::integrated_gpu : DeviceType::discrete_gpu)
               : (type & CL_DEVICE_TYPE_CPU) ? DeviceType::cpu
                                              : DeviceType::other;
      i.software = (type & CL_DEVICE_TYPE_CPU) != 0;
      i.compute_units = device_value<cl_uint>(d, CL_DEVICE_MAX_COMPUTE_UNITS);
      i.global_memory = device_value<cl_ulong>(d, CL_DEVICE_GLOBAL_MEM_SIZE);
      i.max_allocation = device_value<cl_ulong>(d, CL_DEVICE_MAX_MEM_ALLOC_SIZE);
      i.max_work_group = static_cast<std::uint32_t>(device_value<std::size_t>(d, CL_DEVICE_MAX_WORK_GROUP_SIZE));
      i.max_group_count = {0x7fffffffu, 0x7fffffffu, 0x7fffffffu};  // OpenCL 1.2 has no per-dispatch group limit
      i.subgroup_size = 0;                                           // not queryable in OpenCL 1.2
      i.fp16 = device_string(d, CL_DEVICE_EXTENSIONS).find("cl_khr_fp16") != std::string::npos;
      cap_to_host_memory(i);  // PoCL reports a share of physical memory, blind to cgroups
      out.push_back({p, d, i});
    }
  }
  if (out.empty()) throw Error(ErrorCode::backend_unavailable, "OpenCL platforms found but they report no devices");
  return out;
}

struct ClBuffer : BufferImpl {
  ~ClBuffer() override {
    if (mem) clReleaseMemObject(mem);
  }
  cl_mem mem = nullptr;
  void* mapped = nullptr;
};

struct ClRecord : DispatchRecord {
  explicit ClRecord(cl_event e) : event(e) {}
  ~ClRecord() override { clReleaseEvent(event); }
  void wait() override { check(clWaitForEvents(1, &event), "waiting for an OpenCL dispatch"); }
  bool done() override {
    cl_int status = CL_QUEUED;
    clGetEventInfo(event, CL_EVENT_COMMAND_EXECUTION_STATUS, sizeof status, &status, nullptr);
    if (status < 0) throw Error(ErrorCode::device_error, cl_error("OpenCL dispatch failed", status));
    if (status == CL_QUEUED) {
      // Polling alone never starts a command the driver still holds back.
      cl_command_queue q = nullptr;
      if (clGetEventInfo(event, CL_EVENT_COMMAND_QUEUE, sizeof q, &q, nullptr) == CL_SUCCESS && q) clFlush(q);
    }
    return status == CL_COMPLETE;
  }
  std::uint64_t device_ns() override {
    cl_ulong t0 = 0, t1 = 0;
    clGetEventProfilingInfo(event, CL_PROFILING_COMMAND_START, sizeof t0, &t0, nullptr);
    clGetEventProfilingInfo(event, CL_PROFILING_COMMAND_END, sizeof t1, &t1, nullptr);
    return t1 > t0 ? t1 - t0 : 0;
  }
  cl_event event;
};

class OpenClBackend final : public BackendImpl {
 public:
  explicit OpenClBackend(const BackendConfig& config) : cache_(config.cache_dir, "opencl") {
    auto devices = enumerate();
    if (config.device_index < 0 || config.device_index >= static_cast<int>(devices.size()))
      throw Error(ErrorCode::backend_unavailable, "OpenCL device index " + std::to_string(config.device_index) +
                                                      " does not exist (" + std::to_string(devices.size()) +
                                                      " devices)");
    const ClDevice& d = devices[static_cast<std::size_t>(config.device_index)];
    platform_ = d.platform;
    device_ = d.device;
    info_ = d.info;
    work_group_size_ = choose_work_group_size(info_, config.work_group_size);
    cl_int e = CL_SUCCESS;
    context_ = clCreateContext(nullptr, 1, &device_, nullptr, nullptr, &e);
    check(e, "clCreateContext for `" + info_.name + "`", ErrorCode::backend_unavailable);
    queue_ = clCreateCommandQueue(context_, device_, CL_QUEUE_PROFILING_ENABLE, &e);
    if (e != CL_SUCCESS) {
      clReleaseContext(context_);  // no destructor runs for a half-built object
      context_ = nullptr;
    }
    check(e, "clCreateCommandQueue for `" + info_.name + "`", ErrorCode::backend_unavailable);
  }

  ~OpenClBackend() override {
    if (queue_) clFinish(queue_);
    for (auto& [name, k] : kernels_) clReleaseKernel(k);
    for (cl_program p : programs_) clReleaseProgram(p);
    if (queue_) clReleaseCommandQueue(queue_);
    if (context_) clReleaseContext(context_);
  }

  void prepare(const KernelFamily& family) override {
    const EmbeddedFile& src = embedded_file("cl:" + std::string(family.name));
    const std::string options = "-cl-std=CL1.2 -DUMW_WG=" + std::to_string(work_group_size_);
    const std::string key = "opencl|" + platform_string(platform_, CL_PLATFORM_NAME) + "|" + info_.name + "|" +
                            info_.driver + "|" + options + "|" + std::string(family.name) + "|" +
                            hex64(fnv1a64(src.data, src.size));
    cl_program program = nullptr;
    if (auto binary = cache_.read(key)) program = from_binary(*binary);
    if (!program) {
      program = from_source(family, src, options);
      store_binary(program, key);
    }
    programs_.push_back(program);
    for (const auto& entry : family.entries) {
      cl_int e = CL_SUCCESS;
      cl_kernel k = clCreateKernel(program, std::string(entry.name).c_str(), &e);
      check(e, "cannot create OpenCL kernel `" + std::string(entry.name) + "` for `" + info_.name + "`",
            ErrorCode::kernel_build);
      kernels_[&entry] = k;
    }
  }

  std::shared_ptr<DispatchRecord> dispatch(const Launch& l) override {
    cl_kernel k = kernels_.at(l.entry);  // keyed by entry: no string work per dispatch
    // Messages are built only on failure: this is the per-dispatch path.
    auto ok = [&](cl_int e, const char* what) {
      if (e != CL_SUCCESS) check(e, std::string(what) + " `" + std::string(l.entry->name) + "` on `" + info_.name + "`");
    };
    cl_uint arg = 0;
    for (const auto& b : l.buffers) {
      cl_mem m = static_cast<ClBuffer&>(*b).mem;
      ok(clSetKernelArg(k, arg++, sizeof m, &m), "setting a buffer of");
    }
    ok(clSetKernelArg(k, arg, l.params.size(), l.params.data()), "setting the parameters of");
    // PoCL has no non-uniform work-groups: round up, the kernel checks `items`.
    const std::size_t local = work_group_size_;
    const std::size_t global = (std::size_t(l.count) + local - 1) / local * local;
    cl_event ev = nullptr;
    ok(clEnqueueNDRangeKernel(queue_, k, 1, nullptr, &global, &local, 0, nullptr, &ev), "enqueueing");
    return std::make_shared<ClRecord>(ev);
  }

  void flush() override { clFlush(queue_); }
  void finish() override { check(clFinish(queue_), "clFinish on `" + info_.name + "`"); }

  // Non-blocking reads and writes on the in-order queue, flushed so that they
  // start while the caller goes on (OpenCL keeps the cl_mem alive meanwhile).
  Records upload_async(const std::shared_ptr<BufferImpl>& b, std::size_t offset, const void* src,
                       std::size_t bytes) override {
    cl_event ev = nullptr;
    check(clEnqueueWriteBuffer(queue_, static_cast<ClBuffer&>(*b).mem, CL_FALSE, offset, bytes, src, 0, nullptr, &ev),
          "upload of " + std::to_string(bytes) + " bytes to opencl device `" + info_.name + "`");
    clFlush(queue_);
    return {std::make_shared<ClRecord>(ev)};
  }
  Records download_async(const std::shared_ptr<BufferImpl>& b, std::size_t offset, void* dst,
                         std::size_t bytes) override {
    cl_event ev = nullptr;
    check(clEnqueueReadBuffer(queue_, static_cast<ClBuffer&>(*b).mem, CL_FALSE, offset, bytes, dst, 0, nullptr, &ev),
          "download of " + std::to_string(bytes) + " bytes from opencl device `" + info_.name + "`");
    clFlush(queue_);
    return {std::make_shared<ClRecord>(ev)};
  }
  void* map(BufferImpl& b) override {
    auto& cb = static_cast<ClBuffer&>(b);
    cl_int e = CL_SUCCESS;
    cb.mapped = clEnqueueMapBuffer(queue_, cb.mem, CL_TRUE, CL_MAP_READ | CL_MAP_WRITE, 0, std::max<std::size_t>(cb.bytes, 4),
                                   0, nullptr, nullptr, &e);
    check(e, "mapping a " + std::to_string(cb.bytes) + "-byte buffer");
    return cb.mapped;
  }
  void unmap(BufferImpl& b) override {
    auto& cb = static_cast<ClBuffer&>(b);
    if (!cb.mapped) return;
    clEnqueueUnmapMemObject(queue_, cb.mem, cb.mapped, 0, nullptr, nullptr);
    cb.mapped = nullptr;
  }

 protected:
  std::shared_ptr<BufferImpl> allocate_device(std::size_t bytes) override {
    auto b = std::make_shared<ClBuffer>();
    cl_int e = CL_SUCCESS;
    b->mem = clCreateBuffer(context_, CL_MEM_READ_WRITE, std::max<std::size_t>(bytes, 4), nullptr, &e);
    if (e != CL_SUCCESS)
      throw Error(ErrorCode::out_of_memory, cl_error("cannot allocate " + std::to_string(bytes) +
                                                         "-byte buffer on opencl device `" + info_.name + "`", e));
    return b;
  }

 private:
  std::string build_log(cl_program p) const {
    std::size_t n = 0;
    clGetProgramBuildInfo(p, device_, CL_PROGRAM_BUILD_LOG, 0, nullptr, &n);
    std::string log(n, '\0');
    clGetProgramBuildInfo(p, device_, CL_PROGRAM_BUILD_LOG, n, log.data(), nullptr);
    while (!log.empty() && (log.back() == '\0' || log.back() == '\n')) log.pop_back();
    return log;
  }

  // A cached binary the driver rejects (corrupt, other driver) yields nullptr: rebuilt from source.
  cl_program from_binary(const std::vector<unsigned char>& bin) {
    const unsigned char* data = bin.data();
    const std::size_t size = bin.size();
    cl_int status = CL_SUCCESS, e = CL_SUCCESS;
    cl_program p = clCreateProgramWithBinary(context_, 1, &device_, &size, &data, &status, &e);
    if (e != CL_SUCCESS || status != CL_SUCCESS) {
      if (p) clReleaseProgram(p);
      return nullptr;
    }
    if (clBuildProgram(p, 1, &device_, nullptr, nullptr, nullptr) != CL_SUCCESS) {
      clReleaseProgram(p);
      return nullptr;
    }
    return p;
  }

  cl_program from_source(const KernelFamily& family, const EmbeddedFile& src, const std::string& options) {
    const char* text = reinterpret_cast<const char*>(src.data);
    const std::size_t len = src.size;
    cl_int e = CL_SUCCESS;
    cl_program p = clCreateProgramWithSource(context_, 1, &text, &len, &e);
    check(e, "clCreateProgramWithSource(" + std::string(family.name) + ")", ErrorCode::kernel_build);
    e = clBuildProgram(p, 1, &device_, options.c_str(), nullptr, nullptr);
    if (e != CL_SUCCESS) {
      const std::string log = build_log(p);
      clReleaseProgram(p);
      throw Error(ErrorCode::kernel_build, "cannot build kernel family `" + std::string(family.name) +
                                               "` for opencl device `" + info_.name + "` (" + options + "): " +
                                               cl_error_name(e) + "\n" + log.substr(0, 2000));
    }
    return p;
  }

  void store_binary(cl_program p, const std::string& key) {
    std::size_t size = 0;
    if (clGetProgramInfo(p, CL_PROGRAM_BINARY_SIZES, sizeof size, &size, nullptr) != CL_SUCCESS || size == 0) return;
    std::vector<unsigned char> bin(size);
    unsigned char* ptr = bin.data();
    if (clGetProgramInfo(p, CL_PROGRAM_BINARIES, sizeof ptr, &ptr, nullptr) != CL_SUCCESS) return;
    cache_.write(key, bin);  // best effort: a read-only cache directory only costs build time
  }

  DiskCache cache_;
  cl_platform_id platform_ = nullptr;
  cl_device_id device_ = nullptr;
  cl_context context_ = nullptr;
  cl_command_queue queue_ = nullptr;
  std::vector<cl_program> programs_;
  std::map<const KernelEntry*, cl_kernel> kernels_;
};

}  // namespace

std::vector<DeviceInfo> opencl_devices() {
  std::vector<DeviceInfo> out;
  for (auto& d : enumerate()) out.push_back(d.info);
  return out;
}

std::shared_ptr<BackendImpl> make_opencl_backend(const BackendConfig& config) {
  return std::make_shared<OpenClBackend>(config);
}

}  // namespace umwelt::detail
