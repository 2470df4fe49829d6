// UMWELT_REQUIRE_BACKENDS=cpu,opencl,vulkan (set by CI) turns a missing
// backend into a failure instead of silently running fewer conformance cases.
#include "support/backends.hpp"

namespace umwelt::test {
namespace {

TEST(RequiredBackends, EveryRequiredBackendHasAWorkingDevice) {
  auto required = required_backends();
  if (required.empty()) required = {"cpu"};
  const auto reports = discover_devices();
  for (const auto& name : required) {
    auto b = parse_backend(name);
    ASSERT_TRUE(b.has_value()) << "UMWELT_REQUIRE_BACKENDS names unknown backend `" << name << "`";
    bool found = false;
    for (const auto& r : reports)
      if (r.backend == *b) {
        found = !r.devices.empty();
        EXPECT_TRUE(found) << name << " is required but unavailable: " << r.unavailable_reason;
      }
    if (!found) continue;
    ContextOptions o;
    o.backend = name;
    Context c(o);
    EXPECT_EQ(c.backend(), *b);
    Tensor t = c.tensor(DType::u32, {3});
    ops::fill(c, t, 7u);
    EXPECT_EQ(t.download<std::uint32_t>(), (std::vector<std::uint32_t>{7, 7, 7}));
  }
}

TEST(RequiredBackends, ConformanceCoversEveryDiscoveredDevice) {
  // The conformance suites are instantiated over all_devices(); it must list
  // every device discovery reports, cpu first.
  const auto devices = all_devices();
  ASSERT_FALSE(devices.empty());
  EXPECT_EQ(devices.front().backend, Backend::cpu);
  std::size_t n = 0;
  for (const auto& r : discover_devices()) n += r.devices.size();
  EXPECT_EQ(devices.size(), n);
}

}  // namespace
}  // namespace umwelt::test
