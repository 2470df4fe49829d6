// The vulkan backend: SPIR-V compiled from shaders/ at build time and embedded.
// Shaders reach buffers through buffer device addresses in push constants, so a
// buffer is not limited by maxStorageBufferRange (128 MiB on lavapipe) and no
// descriptor sets exist. Dispatches are recorded into batches (one command
// buffer, fence and timestamp pool each) and submitted when a batch fills, on
// flush(), or when something waits: queuing N dispatches costs no round trip.
// Transfers are copies recorded into the same batches, through one reused
// staging ring (host-visible); a download's staging -> host memcpy runs when
// its batch is found complete.
#include <vulkan/vulkan.h>

// Vulkan structs are written as {sType, pNext} with the rest zeroed, the usual idiom.
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"

#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <deque>
#include <map>
#include <optional>

#include "../backend.hpp"
#include "../cache.hpp"
#include "../embedded.hpp"
#include "umwelt/error.hpp"

namespace umwelt::detail {
namespace {

const char* vk_result_name(VkResult r) {
  switch (r) {
    case VK_SUCCESS: return "VK_SUCCESS";
    case VK_NOT_READY: return "VK_NOT_READY";
    case VK_TIMEOUT: return "VK_TIMEOUT";
    case VK_ERROR_OUT_OF_HOST_MEMORY: return "VK_ERROR_OUT_OF_HOST_MEMORY";
    case VK_ERROR_OUT_OF_DEVICE_MEMORY: return "VK_ERROR_OUT_OF_DEVICE_MEMORY";
    case VK_ERROR_INITIALIZATION_FAILED: return "VK_ERROR_INITIALIZATION_FAILED";
    case VK_ERROR_DEVICE_LOST: return "VK_ERROR_DEVICE_LOST";
    case VK_ERROR_INCOMPATIBLE_DRIVER: return "VK_ERROR_INCOMPATIBLE_DRIVER";
    case VK_ERROR_FEATURE_NOT_PRESENT: return "VK_ERROR_FEATURE_NOT_PRESENT";
    case VK_ERROR_EXTENSION_NOT_PRESENT: return "VK_ERROR_EXTENSION_NOT_PRESENT";
    case VK_ERROR_INVALID_SHADER_NV: return "VK_ERROR_INVALID_SHADER_NV";
    default: return "VkResult";
  }
}

void check(VkResult r, const std::string& what, ErrorCode code = ErrorCode::device_error) {
  if (r == VK_SUCCESS) return;
  if (r == VK_ERROR_OUT_OF_DEVICE_MEMORY || r == VK_ERROR_OUT_OF_HOST_MEMORY) code = ErrorCode::out_of_memory;
  throw Error(code, what + ": " + vk_result_name(r) + " (" + std::to_string(static_cast<int>(r)) + ")");
}

// One instance per process: creating instances is slow (loader, ICD scan).
VkInstance shared_instance() {
  static VkInstance instance = [] {
    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "umwelt";
    app.apiVersion = VK_API_VERSION_1_2;
    VkInstanceCreateInfo ci{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    ci.pApplicationInfo = &app;
    VkInstance inst = VK_NULL_HANDLE;
    const VkResult r = vkCreateInstance(&ci, nullptr, &inst);
    if (r == VK_ERROR_INCOMPATIBLE_DRIVER)
      throw Error(ErrorCode::backend_unavailable,
                  "no Vulkan driver: the loader found no ICD (install mesa-vulkan-drivers or a GPU driver)");
    check(r, "vkCreateInstance", ErrorCode::backend_unavailable);
    return inst;
  }();
  return instance;
}

struct VkDeviceCandidate {
  VkPhysicalDevice physical;
  DeviceInfo info;
  std::string unusable;  // why umwelt cannot run on it (empty: usable)
  VkPhysicalDeviceProperties props;
};

std::vector<VkDeviceCandidate> enumerate() {
  VkInstance inst = shared_instance();
  std::uint32_t n = 0;
  check(vkEnumeratePhysicalDevices(inst, &n, nullptr), "vkEnumeratePhysicalDevices", ErrorCode::backend_unavailable);
  if (n == 0) throw Error(ErrorCode::backend_unavailable, "the Vulkan loader reports no physical devices");
  std::vector<VkPhysicalDevice> pds(n);
  vkEnumeratePhysicalDevices(inst, &n, pds.data());
  std::vector<VkDeviceCandidate> out;
  for (VkPhysicalDevice pd : pds) {
    VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
    VkPhysicalDeviceSubgroupProperties subgroup{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES, &driver};
    VkPhysicalDeviceMaintenance3Properties m3{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES, &subgroup};
    VkPhysicalDeviceProperties2 p2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, &m3};
    vkGetPhysicalDeviceProperties2(pd, &p2);
    VkPhysicalDeviceVulkan12Features f12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
    VkPhysicalDeviceFeatures2 f2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &f12};
    vkGetPhysicalDeviceFeatures2(pd, &f2);
    VkPhysicalDeviceMemoryProperties mem;
    vkGetPhysicalDeviceMemoryProperties(pd, &mem);

    const VkPhysicalDeviceProperties& p = p2.properties;
    DeviceInfo i;
    i.backend = Backend::vulkan;
    i.index = static_cast<int>(out.size());
    i.name = p.deviceName;
    i.driver = std::string(driver.driverName) + " " + driver.driverInfo + ", Vulkan " +
               std::to_string(VK_API_VERSION_MAJOR(p.apiVersion)) + "." +
               std::to_string(VK_API_VERSION_MINOR(p.apiVersion)) + "." +
               std::to_string(VK_API_VERSION_PATCH(p.apiVersion));
    switch (p.deviceType) {
      case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: i.type = DeviceType::integrated_gpu; break;
      case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: i.type = DeviceType::discrete_gpu; break;
      case VK_PHYSICAL_DEVICE_TYPE_CPU: i.type = DeviceType::cpu; break;
      default: i.type = DeviceType::other; break;
    }
    i.software = p.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
    i.compute_units = 0;  // Vulkan does not report it
    for (std::uint32_t h = 0; h < mem.memoryHeapCount; ++h)
      if (mem.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)
        i.global_memory = std::max<std::uint64_t>(i.global_memory, mem.memoryHeaps[h].size);
    // A shader indexes 32-bit words with a signed 32-bit index: 8 GiB at most.
    i.max_allocation = std::min<std::uint64_t>({m3.maxMemoryAllocationSize, i.global_memory, 8ull << 30});
    i.max_work_group = std::min(p.limits.maxComputeWorkGroupInvocations, p.limits.maxComputeWorkGroupSize[0]);
    i.max_group_count = {p.limits.maxComputeWorkGroupCount[0], p.limits.maxComputeWorkGroupCount[1],
                         p.limits.maxComputeWorkGroupCount[2]};
    i.subgroup_size = subgroup.subgroupSize;
    i.fp16 = f12.shaderFloat16 == VK_TRUE;
    cap_to_host_memory(i);

    VkDeviceCandidate c{pd, i, "", p};
    if (p.apiVersion < VK_API_VERSION_1_2)
      c.unusable = "device supports Vulkan " + std::to_string(VK_API_VERSION_MINOR(p.apiVersion)) +
                   ".x, umwelt needs 1.2";
    else if (!f12.bufferDeviceAddress)
      c.unusable = "device lacks the bufferDeviceAddress feature umwelt's shaders use";
    out.push_back(c);
  }
  return out;
}

struct VkBuf : BufferImpl {
  VkDevice device = VK_NULL_HANDLE;
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkDeviceAddress address = 0;
  void* mapped = nullptr;          // persistent mapping of host-visible memory
  std::vector<unsigned char> shadow;  // map() copy for device-local memory
  BackendImpl* charged = nullptr;     // a staging ring: its bytes count against this backend's budget
  ~VkBuf() override {
    if (buffer) vkDestroyBuffer(device, buffer, nullptr);
    if (memory) vkFreeMemory(device, memory, nullptr);
    if (charged) charged->release_bytes(bytes);
  }
};

constexpr std::uint32_t kBatchDispatches = 256;  // operations (dispatches, copies) per batch
// The staging ring is host memory counted in bytes_in_use. The context takes
// its smallest size when it is made; it grows (at least doubling) while
// in-flight data fills it, up to its maximum and to a quarter of what the
// memory budget still allows, so buffers allocated later still fit; past that
// a transfer waits for the oldest batch using it. Larger transfers go through
// it in parts (of at most half the ring where it cannot grow).
constexpr std::size_t kRingSmallest = std::size_t{4} << 10;
constexpr std::size_t kRingMax = std::size_t{64} << 20;
constexpr std::size_t kTransferPart = kRingMax / 4;
constexpr std::size_t kRingAlign = 64;

// A download's last step: staging ring -> host memory, once the copy ran.
struct HostCopy {
  const void* from;
  void* to;
  std::size_t bytes;
};

// Results of one batch, shared with the records that point into it.
struct BatchTimes {
  std::vector<std::uint64_t> ns;
  bool complete = false;
};

struct Batch {
  VkCommandBuffer cmd = VK_NULL_HANDLE;
  VkFence fence = VK_NULL_HANDLE;
  VkQueryPool queries = VK_NULL_HANDLE;
  std::uint32_t used = 0;
  bool submitted = false;
  std::vector<std::shared_ptr<BufferImpl>> keep;  // buffers the recorded work uses (staging rings included)
  std::shared_ptr<BatchTimes> times;
  std::vector<HostCopy> downloads;  // done when the batch completed
  // Staging-ring bytes this batch holds, in ring generation `ring_generation`;
  // completing it frees the ring up to ring_end.
  std::uint64_t ring_generation = 0;
  std::size_t ring_bytes = 0, ring_end = 0;
};

class VulkanBackend;

struct VkRecord : DispatchRecord {
  VulkanBackend* backend;
  std::shared_ptr<Batch> batch;  // null once the batch completed
  std::shared_ptr<BatchTimes> times;
  std::uint32_t slot;
  VkRecord(VulkanBackend* b, std::shared_ptr<Batch> bt, std::uint32_t s)
      : backend(b), batch(std::move(bt)), times(batch->times), slot(s) {}
  void wait() override;
  bool done() override;
  std::uint64_t device_ns() override { return times->complete ? times->ns[slot] : 0; }
};

class VulkanBackend final : public BackendImpl {
 public:
  explicit VulkanBackend(const BackendConfig& config) : cache_(config.cache_dir, "vulkan") {
    auto devices = enumerate();
    if (config.device_index < 0 || config.device_index >= static_cast<int>(devices.size()))
      throw Error(ErrorCode::backend_unavailable, "Vulkan device index " + std::to_string(config.device_index) +
                                                      " does not exist (" + std::to_string(devices.size()) +
                                                      " devices)");
    const VkDeviceCandidate& c = devices[static_cast<std::size_t>(config.device_index)];
    if (!c.unusable.empty()) throw Error(ErrorCode::backend_unavailable, "Vulkan device `" + c.info.name + "`: " + c.unusable);
    physical_ = c.physical;
    props_ = c.props;
    info_ = c.info;
    work_group_size_ = choose_work_group_size(info_, config.work_group_size);
    timestamp_period_ = props_.limits.timestampPeriod;

    std::uint32_t nq = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(physical_, &nq, nullptr);
    std::vector<VkQueueFamilyProperties> qf(nq);
    vkGetPhysicalDeviceQueueFamilyProperties(physical_, &nq, qf.data());
    queue_family_ = UINT32_MAX;
    for (std::uint32_t q = 0; q < nq; ++q)
      if (qf[q].queueFlags & VK_QUEUE_COMPUTE_BIT) {
        queue_family_ = q;
        break;
      }
    if (queue_family_ == UINT32_MAX)
      throw Error(ErrorCode::backend_unavailable, "Vulkan device `" + info_.name + "` has no compute queue");
    timestamp_mask_ = qf[queue_family_].timestampValidBits >= 64
                          ? ~0ull
                          : (qf[queue_family_].timestampValidBits == 0 ? 0ull
                                                                      : (1ull << qf[queue_family_].timestampValidBits) - 1);

    const float priority = 1.0f;
    VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    qci.queueFamilyIndex = queue_family_;
    qci.queueCount = 1;
    qci.pQueuePriorities = &priority;
    VkPhysicalDeviceVulkan12Features f12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
    f12.bufferDeviceAddress = VK_TRUE;
    // 64-bit integers where the device has them. The exact ray traversal of the
    // raycast and elevation families needs them, and every family is built when
    // a context starts, so a device without shaderInt64 cannot run a context:
    // prepare() refuses it (an explicit vulkan is an error, auto moves on).
    VkPhysicalDeviceFeatures supported{};
    vkGetPhysicalDeviceFeatures(physical_, &supported);
    VkPhysicalDeviceFeatures enabled{};
    enabled.shaderInt64 = supported.shaderInt64;
    shader_int64_ = supported.shaderInt64 == VK_TRUE;
    VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO, &f12};
    dci.pEnabledFeatures = &enabled;
    dci.queueCreateInfoCount = 1;
    dci.pQueueCreateInfos = &qci;
    check(vkCreateDevice(physical_, &dci, nullptr, &device_), "vkCreateDevice for `" + info_.name + "`",
          ErrorCode::backend_unavailable);
    vkGetDeviceQueue(device_, queue_family_, 0, &queue_);
    try {
      finish_setup();
    } catch (...) {
      release();  // no destructor runs for a half-built object
      throw;
    }
  }

  void finish_setup() {
    VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pci.queueFamilyIndex = queue_family_;
    check(vkCreateCommandPool(device_, &pci, nullptr, &pool_), "vkCreateCommandPool");

    vkGetPhysicalDeviceMemoryProperties(physical_, &memory_props_);
    // Discrete GPUs keep buffers in device-local memory and copy through a
    // staging buffer; UMA devices (integrated, lavapipe) map buffers directly.
    // UMWELT_VULKAN_STAGING=1 forces the staging path so CI exercises it.
    const char* staging = std::getenv("UMWELT_VULKAN_STAGING");
    use_staging_ = info_.type == DeviceType::discrete_gpu || (staging && std::string(staging) == "1");
    load_pipeline_cache();
  }

  ~VulkanBackend() override {
    if (!device_) return;
    try {
      finish();
    } catch (...) {
      // the device is going away; errors were reported to whoever waited
    }
    save_pipeline_cache();
    release();
  }

  // Destroys every Vulkan object this backend made (null handles are skipped by Vulkan).
  void release() {
    open_.reset();
    in_flight_.clear();
    free_batches_.clear();
    ring_.reset();
    for (auto& b : all_batches_) {
      b->keep.clear();  // buffers (and old staging rings) die before the device
      vkDestroyFence(device_, b->fence, nullptr);
      vkDestroyQueryPool(device_, b->queries, nullptr);
    }
    for (auto& [name, p] : pipelines_) {
      vkDestroyPipeline(device_, p.pipeline, nullptr);
      vkDestroyPipelineLayout(device_, p.layout, nullptr);
    }
    all_batches_.clear();
    pipelines_.clear();
    if (pipeline_cache_) vkDestroyPipelineCache(device_, pipeline_cache_, nullptr);
    if (pool_) vkDestroyCommandPool(device_, pool_, nullptr);
    vkDestroyDevice(device_, nullptr);
    device_ = VK_NULL_HANDLE;
  }

  void prepare(const KernelFamily& family) override {
    if (family.int64 && !shader_int64_)
      throw Error(ErrorCode::kernel_build, "cannot build kernel family `" + std::string(family.name) +
                                               "` for vulkan device `" + info_.name +
                                               "`: it needs 64-bit integers in shaders (shaderInt64), which the "
                                               "device does not support");
    for (const auto& entry : family.entries) {
      const EmbeddedFile& spv = embedded_file("spv:" + std::string(entry.name));
      const std::string what = "cannot build kernel `" + std::string(entry.name) + "` (family `" +
                               std::string(family.name) + "`) for vulkan device `" + info_.name + "`";
      VkShaderModuleCreateInfo smci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
      smci.codeSize = spv.size;
      smci.pCode = reinterpret_cast<const std::uint32_t*>(spv.data);
      VkShaderModule module = VK_NULL_HANDLE;
      check(vkCreateShaderModule(device_, &smci, nullptr, &module), what, ErrorCode::kernel_build);

      Pipeline p;
      p.push_size = entry.buffer_count * 8 + entry.params_size;
      VkPushConstantRange range{VK_SHADER_STAGE_COMPUTE_BIT, 0, p.push_size};
      VkPipelineLayoutCreateInfo lci{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
      lci.pushConstantRangeCount = 1;
      lci.pPushConstantRanges = &range;
      VkResult r = vkCreatePipelineLayout(device_, &lci, nullptr, &p.layout);
      if (r != VK_SUCCESS) vkDestroyShaderModule(device_, module, nullptr);
      check(r, what, ErrorCode::kernel_build);

      // The work-group size is specialisation constant 0 (shaders/common.glsl).
      const std::uint32_t wg = work_group_size_;
      VkSpecializationMapEntry map{0, 0, sizeof wg};
      VkSpecializationInfo spec{1, &map, sizeof wg, &wg};
      VkComputePipelineCreateInfo cci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
      cci.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
      cci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
      cci.stage.module = module;
      cci.stage.pName = "main";
      cci.stage.pSpecializationInfo = &spec;
      cci.layout = p.layout;
      r = vkCreateComputePipelines(device_, pipeline_cache_, 1, &cci, nullptr, &p.pipeline);
      vkDestroyShaderModule(device_, module, nullptr);
      if (r != VK_SUCCESS) vkDestroyPipelineLayout(device_, p.layout, nullptr);
      check(r, what, ErrorCode::kernel_build);
      pipelines_[&entry] = p;
    }
  }

  std::shared_ptr<DispatchRecord> dispatch(const Launch& l) override {
    const Pipeline& p = pipelines_.at(l.entry);  // keyed by entry: no string work per dispatch
    Batch& b = open_batch();
    const std::uint32_t slot = b.used++;
    unsigned char push[128];
    std::uint32_t pos = 0;
    for (const auto& buf : l.buffers) {
      const VkDeviceAddress a = static_cast<VkBuf&>(*buf).address;
      std::memcpy(push + pos, &a, 8);
      pos += 8;
      b.keep.push_back(buf);
    }
    std::memcpy(push + pos, l.params.data(), l.params.size());

    // Every dispatch waits for the writes of everything before it (in this
    // batch or an earlier submission): in-order semantics like OpenCL's queue.
    VkMemoryBarrier barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    barrier.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
    vkCmdPipelineBarrier(b.cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                         VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &barrier, 0, nullptr, 0, nullptr);
    vkCmdWriteTimestamp(b.cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, b.queries, 2 * slot);
    vkCmdBindPipeline(b.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.pipeline);
    vkCmdPushConstants(b.cmd, p.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, p.push_size, push);
    vkCmdDispatch(b.cmd, (l.count + work_group_size_ - 1) / work_group_size_, 1, 1);
    vkCmdWriteTimestamp(b.cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, b.queries, 2 * slot + 1);
    return std::make_shared<VkRecord>(this, open_, slot);
  }

  void flush() override {
    if (open_) submit_open();
  }

  void finish() override {
    flush();
    while (!in_flight_.empty()) complete(in_flight_.front());
  }

  bool fence_signaled(const Batch& b) const { return vkGetFenceStatus(device_, b.fence) == VK_SUCCESS; }

  // Waits for the batch holding a record; called by VkRecord.
  void wait_for(const std::shared_ptr<Batch>& b) {
    if (!b->submitted) submit_open();
    while (!b->times->complete) complete(in_flight_.front());
  }

  // Queued transfers always go through the staging ring, also where buffers
  // are mapped (UMA): a copy recorded in the stream cannot overwrite data that
  // an earlier queued dispatch still reads, nor miss what it writes.
  Records upload_async(const std::shared_ptr<BufferImpl>& bi, std::size_t offset, const void* src,
                       std::size_t bytes) override {
    auto& b = static_cast<VkBuf&>(*bi);
    Records out;
    for (std::size_t done = 0; done < bytes;) {
      const Staged st = stage(std::min(bytes - done, kTransferPart));
      const std::size_t n = st.bytes;
      std::memcpy(static_cast<unsigned char*>(st.ring->mapped) + st.offset, static_cast<const unsigned char*>(src) + done,
                  n);
      out.push_back(record_copy(st, st.ring->buffer, st.offset, b.buffer, offset + done, n, bi));
      done += n;
    }
    return out;
  }

  Records download_async(const std::shared_ptr<BufferImpl>& bi, std::size_t offset, void* dst,
                         std::size_t bytes) override {
    auto& b = static_cast<VkBuf&>(*bi);
    Records out;
    for (std::size_t done = 0; done < bytes;) {
      const Staged st = stage(std::min(bytes - done, kTransferPart));
      const std::size_t n = st.bytes;
      out.push_back(record_copy(st, b.buffer, offset + done, st.ring->buffer, st.offset, n, bi));
      open_->downloads.push_back(
          {static_cast<unsigned char*>(st.ring->mapped) + st.offset, static_cast<unsigned char*>(dst) + done, n});
      done += n;
    }
    return out;
  }

  // Blocking transfers of mapped (UMA) buffers copy directly once the queue is
  // idle; the others are the queued transfer, waited for.
  void upload(const std::shared_ptr<BufferImpl>& bi, std::size_t offset, const void* src, std::size_t bytes) override {
    auto& b = static_cast<VkBuf&>(*bi);
    if (!b.mapped) return BackendImpl::upload(bi, offset, src, bytes);
    finish();
    std::memcpy(static_cast<unsigned char*>(b.mapped) + offset, src, bytes);
  }

  void download(const std::shared_ptr<BufferImpl>& bi, std::size_t offset, void* dst, std::size_t bytes) override {
    auto& b = static_cast<VkBuf&>(*bi);
    if (!b.mapped) return BackendImpl::download(bi, offset, dst, bytes);
    finish();
    std::memcpy(dst, static_cast<unsigned char*>(b.mapped) + offset, bytes);
  }

  void* map(BufferImpl& bi) override {
    auto& b = static_cast<VkBuf&>(bi);
    finish();
    if (b.mapped) return b.mapped;
    b.shadow.resize(b.bytes);
    for (const auto& r : download_async(unowned(b), 0, b.shadow.data(), b.bytes)) r->wait();
    return b.shadow.data();
  }

  void unmap(BufferImpl& bi) override {
    auto& b = static_cast<VkBuf&>(bi);
    if (b.mapped || b.shadow.empty()) return;
    for (const auto& r : upload_async(unowned(b), 0, b.shadow.data(), b.bytes)) r->wait();
    b.shadow.clear();
    b.shadow.shrink_to_fit();
  }

 protected:
  std::shared_ptr<BufferImpl> allocate_device(std::size_t bytes) override {
    return allocate_buffer(bytes, use_staging_ ? Memory::device : Memory::mapped);
  }

 private:
  struct Pipeline {
    VkPipelineLayout layout = VK_NULL_HANDLE;
    VkPipeline pipeline = VK_NULL_HANDLE;
    std::uint32_t push_size = 0;
  };

  std::uint32_t memory_type(std::uint32_t bits, VkMemoryPropertyFlags want) const {
    for (std::uint32_t i = 0; i < memory_props_.memoryTypeCount; ++i)
      if ((bits & (1u << i)) && (memory_props_.memoryTypes[i].propertyFlags & want) == want) return i;
    return UINT32_MAX;
  }

  // device: device-local, reached through staging copies; mapped: host-visible
  // and mapped (UMA buffers); staging: the staging ring, in host memory the CPU
  // reads fast (cached where offered, not the write-combined BAR window).
  enum class Memory { device, mapped, staging };

  std::shared_ptr<VkBuf> allocate_buffer(std::size_t bytes, Memory use) {
    const bool host_visible = use != Memory::device;
    auto b = std::make_shared<VkBuf>();
    b->device = device_;
    const std::string what = "cannot allocate " + std::to_string(bytes) + "-byte buffer on vulkan device `" + info_.name + "`";
    VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bci.size = std::max<std::size_t>(bytes, 4);
    bci.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT |
                VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    bci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    check(vkCreateBuffer(device_, &bci, nullptr, &b->buffer), what, ErrorCode::out_of_memory);
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(device_, b->buffer, &req);
    std::uint32_t type = UINT32_MAX;
    const VkMemoryPropertyFlags coherent = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    if (use == Memory::staging) {
      type = memory_type(req.memoryTypeBits, coherent | VK_MEMORY_PROPERTY_HOST_CACHED_BIT);
      if (type == UINT32_MAX) type = memory_type(req.memoryTypeBits, coherent);
    } else if (use == Memory::mapped) {
      type = memory_type(req.memoryTypeBits, coherent | VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
      if (type == UINT32_MAX) type = memory_type(req.memoryTypeBits, coherent);
    } else {
      type = memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    }
    if (type == UINT32_MAX) throw Error(ErrorCode::out_of_memory, what + ": no suitable memory type");
    VkMemoryAllocateFlagsInfo flags{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_FLAGS_INFO};
    flags.flags = VK_MEMORY_ALLOCATE_DEVICE_ADDRESS_BIT;
    VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO, &flags};
    mai.allocationSize = req.size;
    mai.memoryTypeIndex = type;
    check(vkAllocateMemory(device_, &mai, nullptr, &b->memory), what, ErrorCode::out_of_memory);
    check(vkBindBufferMemory(device_, b->buffer, b->memory, 0), what);
    // Only buffers meant for host access are mapped; the others go through
    // staging copies even where their memory happens to be host visible (lavapipe).
    if (host_visible) check(vkMapMemory(device_, b->memory, 0, VK_WHOLE_SIZE, 0, &b->mapped), what);
    VkBufferDeviceAddressInfo ai{VK_STRUCTURE_TYPE_BUFFER_DEVICE_ADDRESS_INFO};
    ai.buffer = b->buffer;
    b->address = vkGetBufferDeviceAddress(device_, &ai);
    return b;
  }

  std::shared_ptr<Batch> take_batch() {
    std::shared_ptr<Batch> b;
    if (!free_batches_.empty()) {
      b = free_batches_.back();
      free_batches_.pop_back();
      check(vkResetCommandBuffer(b->cmd, 0), "vkResetCommandBuffer");
      check(vkResetFences(device_, 1, &b->fence), "vkResetFences");
    } else {
      b = std::make_shared<Batch>();
      VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
      ai.commandPool = pool_;
      ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
      ai.commandBufferCount = 1;
      check(vkAllocateCommandBuffers(device_, &ai, &b->cmd), "vkAllocateCommandBuffers");
      VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
      check(vkCreateFence(device_, &fci, nullptr, &b->fence), "vkCreateFence");
      VkQueryPoolCreateInfo qci{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
      qci.queryType = VK_QUERY_TYPE_TIMESTAMP;
      qci.queryCount = 2 * kBatchDispatches;
      check(vkCreateQueryPool(device_, &qci, nullptr, &b->queries), "vkCreateQueryPool");
      all_batches_.push_back(b);
    }
    b->used = 0;
    b->submitted = false;
    b->times = std::make_shared<BatchTimes>();
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    check(vkBeginCommandBuffer(b->cmd, &bi), "vkBeginCommandBuffer");
    vkCmdResetQueryPool(b->cmd, b->queries, 0, 2 * kBatchDispatches);
    return b;
  }

  void submit_open() {
    std::shared_ptr<Batch> b = std::move(open_);
    open_.reset();
    if (!b) return;
    // Make the batch's writes visible to the host once its fence signals.
    VkMemoryBarrier barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    barrier.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_HOST_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT;
    vkCmdPipelineBarrier(b->cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                         VK_PIPELINE_STAGE_HOST_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &barrier, 0, nullptr, 0,
                         nullptr);
    check(vkEndCommandBuffer(b->cmd), "vkEndCommandBuffer");
    VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    si.commandBufferCount = 1;
    si.pCommandBuffers = &b->cmd;
    check(vkQueueSubmit(queue_, 1, &si, b->fence), "vkQueueSubmit on `" + info_.name + "`");
    b->submitted = true;
    in_flight_.push_back(b);
  }

  // Waits for the oldest in-flight batch, reads its timestamps, recycles it.
  void complete(std::shared_ptr<Batch> b) {
    check(vkWaitForFences(device_, 1, &b->fence, VK_TRUE, UINT64_MAX), "waiting for vulkan work on `" + info_.name + "`");
    std::vector<std::uint64_t> stamps(2 * b->used);
    if (b->used && timestamp_mask_) {
      check(vkGetQueryPoolResults(device_, b->queries, 0, 2 * b->used, stamps.size() * 8, stamps.data(), 8,
                                  VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
            "vkGetQueryPoolResults");
    }
    b->times->ns.resize(b->used);
    for (std::uint32_t i = 0; i < b->used; ++i) {
      const std::uint64_t t0 = stamps[2 * i] & timestamp_mask_, t1 = stamps[2 * i + 1] & timestamp_mask_;
      b->times->ns[i] = t1 > t0 ? static_cast<std::uint64_t>(static_cast<double>(t1 - t0) * timestamp_period_) : 0;
    }
    for (const HostCopy& c : b->downloads) std::memcpy(c.to, c.from, c.bytes);
    b->downloads.clear();
    if (b->ring_bytes && b->ring_generation == ring_generation_) {
      ring_used_ -= b->ring_bytes;
      ring_tail_ = b->ring_end;
    }
    b->ring_bytes = 0;
    b->times->complete = true;
    b->keep.clear();
    in_flight_.pop_front();
    free_batches_.push_back(b);
  }

  // The open batch, with room for one more operation.
  Batch& open_batch() {
    if (!open_ || open_->used == kBatchDispatches) {
      if (open_) submit_open();
      open_ = take_batch();
    }
    return *open_;
  }

  // Completes the in-flight batches that already finished, oldest first; never blocks.
  void reap_finished() {
    while (!in_flight_.empty() && fence_signaled(*in_flight_.front())) complete(in_flight_.front());
  }

  // Part of the staging ring reserved for one copy.
  struct Staged {
    std::shared_ptr<VkBuf> ring;
    std::size_t offset = 0;    // where the copy's bytes go
    std::size_t bytes = 0;     // the copy's bytes (at most what was asked for)
    std::size_t reserved = 0;  // ring bytes taken (alignment and wrap-around waste included)
    std::size_t end = 0;       // ring position after it
  };

  static std::size_t ring_aligned(std::size_t n) { return (n + kRingAlign - 1) / kRingAlign * kRingAlign; }

  // Reserves ring space for the next at most n (<= kTransferPart) bytes of a
  // copy about to be recorded: reaps finished batches, grows the ring while
  // under its maximum and the budget, else waits for the oldest batch holding
  // ring bytes. A ring the budget keeps small takes the copy in smaller parts.
  Staged stage(std::size_t n) {
    for (;;) {
      reap_finished();
      if (auto st = ring_take(n)) return *st;
      if (grow_ring(ring_aligned(n))) continue;
      if (ring_aligned(n) > ring_->bytes / 2) {
        n = ring_->bytes / 2;  // the ring cannot grow: a part it can hold beside another
      } else if (!in_flight_.empty()) {
        complete(in_flight_.front());
      } else if (open_) {
        submit_open();  // the ring's bytes belong to the batch being recorded
      } else {
        throw Error(ErrorCode::device_error, "vulkan staging ring: no space although no work is queued");
      }
    }
  }

  // Bytes in [tail, head) (wrapping) are in use by unfinished batches.
  std::optional<Staged> ring_take(std::size_t n) {
    const std::size_t need = ring_aligned(n);
    const std::size_t cap = ring_->bytes;
    if (ring_used_ == 0) ring_head_ = ring_tail_ = 0;
    std::size_t at = 0, waste = 0;
    if (ring_used_ == 0 || ring_head_ > ring_tail_) {  // free: [head, cap) and [0, tail)
      if (cap - ring_head_ >= need) {
        at = ring_head_;
      } else if (ring_tail_ >= need) {
        at = 0;
        waste = cap - ring_head_;
      } else {
        return std::nullopt;
      }
    } else if (ring_tail_ - ring_head_ >= need) {  // free: [head, tail)
      at = ring_head_;
    } else {
      return std::nullopt;
    }
    ring_head_ = at + need;
    ring_used_ += waste + need;
    return Staged{ring_, at, n, waste + need, ring_head_};
  }

  // A new, larger ring for a copy of `need` bytes: the largest power of two
  // from twice the current ring up to what the copy needs that fits in a
  // quarter of the budget's room; false where none does.
  bool grow_ring(std::size_t need) {
    std::size_t cap = 2 * ring_->bytes, want = cap;
    while (want < need) want *= 2;
    want = std::min(want, kRingMax);
    const std::uint64_t room = budget_room() / 4;
    if (cap > room || cap > kRingMax) return false;
    while (cap * 2 <= want && cap * 2 <= room) cap *= 2;
    if (!try_charge(cap)) return false;
    replace_ring(cap);
    return true;
  }

  // The ring as `cap` bytes already charged to the budget. The old ring lives
  // on in the batches that still use it (Batch::keep).
  void replace_ring(std::size_t cap) {
    try {
      ring_ = allocate_buffer(cap, Memory::staging);
    } catch (...) {
      release_bytes(cap);
      throw;
    }
    ring_->bytes = cap;
    ring_->charged = this;
    ++ring_generation_;
    ring_head_ = ring_tail_ = ring_used_ = 0;
  }

 public:
  void reserve_transfer_memory() override {
    if (!try_charge(kRingSmallest))
      throw Error(ErrorCode::out_of_memory,
                  "the memory budget of " + std::to_string(budget()) + " bytes (UMWELT_MEMORY_BUDGET) cannot hold the " +
                      std::to_string(kRingSmallest) + "-byte vulkan staging ring that queued transfers need");
    replace_ring(kRingSmallest);
  }

 private:
  // Records one copy into the open batch, between barriers that order it with
  // the dispatches and copies around it, with timestamps for its device time.
  std::shared_ptr<DispatchRecord> record_copy(const Staged& st, VkBuffer from, std::size_t from_offset, VkBuffer to,
                                              std::size_t to_offset, std::size_t bytes,
                                              const std::shared_ptr<BufferImpl>& user) {
    Batch& b = open_batch();
    if (b.ring_generation != ring_generation_) {
      b.ring_generation = ring_generation_;  // bytes of an older ring are no longer counted
      b.ring_bytes = 0;
    }
    b.ring_bytes += st.reserved;
    b.ring_end = st.end;
    b.keep.push_back(st.ring);
    if (user) b.keep.push_back(user);
    const std::uint32_t slot = b.used++;
    // Earlier dispatches' and copies' writes (and reads: execution order) come first.
    VkMemoryBarrier barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    barrier.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
    vkCmdPipelineBarrier(b.cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                         VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &barrier, 0, nullptr, 0, nullptr);
    vkCmdWriteTimestamp(b.cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, b.queries, 2 * slot);
    const VkBufferCopy region{from_offset, to_offset, bytes};
    vkCmdCopyBuffer(b.cmd, from, to, 1, &region);
    vkCmdWriteTimestamp(b.cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, b.queries, 2 * slot + 1);
    // Later dispatches wait for it through their own barrier (TRANSFER -> COMPUTE).
    return std::make_shared<VkRecord>(this, open_, slot);
  }

  // A handle for a buffer the caller keeps alive and waits on (map/unmap).
  static std::shared_ptr<BufferImpl> unowned(VkBuf& b) { return std::shared_ptr<BufferImpl>(std::shared_ptr<void>(), &b); }

  std::string pipeline_cache_key() const {
    std::string key = "vulkan|" + std::string(props_.deviceName) + "|" + std::to_string(props_.vendorID) + "|" +
                      std::to_string(props_.deviceID) + "|" + std::to_string(props_.driverVersion) + "|";
    for (std::uint8_t u : props_.pipelineCacheUUID) key += hex64(u).substr(14);
    return key;
  }

  // Vulkan's own header check (vendor, device, UUID) on top of the DiskCache
  // key and checksum: data from another driver is never handed to it.
  void load_pipeline_cache() {
    std::vector<unsigned char> data;
    if (auto cached = cache_.read(pipeline_cache_key())) {
      const auto& d = *cached;
      std::uint32_t header[4] = {};
      if (d.size() >= 32) std::memcpy(header, d.data(), 16);
      if (d.size() >= 32 && header[0] >= 32 && header[1] == VK_PIPELINE_CACHE_HEADER_VERSION_ONE &&
          header[2] == props_.vendorID && header[3] == props_.deviceID &&
          std::memcmp(d.data() + 16, props_.pipelineCacheUUID, VK_UUID_SIZE) == 0)
        data = d;
    }
    VkPipelineCacheCreateInfo ci{VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
    ci.initialDataSize = data.size();
    ci.pInitialData = data.empty() ? nullptr : data.data();
    if (vkCreatePipelineCache(device_, &ci, nullptr, &pipeline_cache_) != VK_SUCCESS) {
      ci.initialDataSize = 0;
      ci.pInitialData = nullptr;
      check(vkCreatePipelineCache(device_, &ci, nullptr, &pipeline_cache_), "vkCreatePipelineCache");
    }
    loaded_cache_size_ = data.size();
  }

  void save_pipeline_cache() {
    if (!pipeline_cache_) return;
    std::size_t size = 0;
    if (vkGetPipelineCacheData(device_, pipeline_cache_, &size, nullptr) != VK_SUCCESS || size == 0) return;
    std::vector<unsigned char> data(size);
    if (vkGetPipelineCacheData(device_, pipeline_cache_, &size, data.data()) != VK_SUCCESS) return;
    data.resize(size);
    if (size != loaded_cache_size_) cache_.write(pipeline_cache_key(), data);  // best effort
  }

  DiskCache cache_;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkPhysicalDeviceProperties props_{};
  VkPhysicalDeviceMemoryProperties memory_props_{};
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  std::uint32_t queue_family_ = 0;
  bool shader_int64_ = false;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkPipelineCache pipeline_cache_ = VK_NULL_HANDLE;
  std::size_t loaded_cache_size_ = 0;
  std::map<const KernelEntry*, Pipeline> pipelines_;
  std::shared_ptr<Batch> open_;
  std::deque<std::shared_ptr<Batch>> in_flight_;
  std::vector<std::shared_ptr<Batch>> free_batches_, all_batches_;
  float timestamp_period_ = 1.f;
  std::uint64_t timestamp_mask_ = ~0ull;
  bool use_staging_ = false;
  std::shared_ptr<VkBuf> ring_;  // the staging ring (generation ring_generation_)
  std::uint64_t ring_generation_ = 0;
  std::size_t ring_head_ = 0, ring_tail_ = 0, ring_used_ = 0;
};

void VkRecord::wait() {
  if (times->complete) return;
  backend->wait_for(batch);
  batch.reset();
}

bool VkRecord::done() {
  if (times->complete) return true;
  // Submitted batches are only recycled after completion, so an incomplete
  // record's batch is still the one that holds its work.
  if (!batch->submitted || !backend->fence_signaled(*batch)) return false;
  backend->wait_for(batch);  // completes it: timestamps read, downloads copied to the host
  batch.reset();
  return true;
}

}  // namespace

std::vector<DeviceInfo> vulkan_devices() {
  std::vector<DeviceInfo> out;
  for (auto& c : enumerate()) out.push_back(c.info);
  return out;
}

std::shared_ptr<BackendImpl> make_vulkan_backend(const BackendConfig& config) {
  return std::make_shared<VulkanBackend>(config);
}

}  // namespace umwelt::detail
