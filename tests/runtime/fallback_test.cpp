// Backend choice and fallback: explicit choices fail loudly, `auto` falls back
// to cpu with a reason. Fault injection (ContextOptions::fail, UMWELT_FAIL)
// makes the failure paths run on CI, where `auto` would otherwise pick cpu.
#include <cstdlib>

#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {

bool have(Backend b) {
  for (const auto& r : discover_devices())
    if (r.backend == b && !r.devices.empty()) return true;
  return false;
}

bool required(Backend b) {
  for (const auto& name : required_backends())
    if (name == to_string(b)) return true;
  return false;
}

#define REQUIRE_OR_SKIP(b)                                                             \
  do {                                                                                 \
    if (!have(b)) {                                                                    \
      if (required(b)) FAIL() << to_string(b) << " is required but not available";     \
      GTEST_SKIP() << to_string(b) << " not available";                               \
    }                                                                                  \
  } while (0)

void expect_error(const ContextOptions& o, ErrorCode code, std::initializer_list<const char*> needles) {
  try {
    Context c(o);
    ADD_FAILURE() << "context created on " << to_string(c.backend()) << "; expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    for (const char* n : needles) EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what();
  }
}

TEST(Fallback, ExplicitBackendThatFailsToStartIsAnError) {
  UMWELT_REQUIRE_FAULT_INJECTION();
  for (Backend b : {Backend::opencl, Backend::vulkan}) {
    ContextOptions o;
    o.backend = std::string(to_string(b));
    o.fail = std::string(to_string(b));
    expect_error(o, ErrorCode::backend_unavailable, {"UMWELT_BACKEND=", "fault injection"});
  }
}

TEST(Fallback, ExplicitBackendWithAKernelThatFailsToBuildIsAnError) {
  UMWELT_REQUIRE_FAULT_INJECTION();
  for (Backend b : {Backend::opencl, Backend::vulkan}) {
    if (!have(b)) continue;
    ContextOptions o;
    o.backend = std::string(to_string(b));
    o.fail = std::string(to_string(b)) + ":reduce";
    expect_error(o, ErrorCode::kernel_build, {"`reduce`", std::string(to_string(b)).c_str()});
  }
}

TEST(Fallback, AutoFallsBackToCpuWhenTheChosenBackendFailsToStart) {
  UMWELT_REQUIRE_FAULT_INJECTION();
  REQUIRE_OR_SKIP(Backend::vulkan);
  ContextOptions o;
  o.backend = "auto";
  o.allow_software_devices = true;
  o.fail = "vulkan,opencl";
  Context c(o);
  EXPECT_EQ(c.backend(), Backend::cpu);
  EXPECT_NE(c.fallback_reason().find("vulkan"), std::string::npos) << c.fallback_reason();
}

// The order `auto` tries: Vulkan, then OpenCL, then cpu. Each failure is kept.
TEST(Fallback, AutoTriesOpenClWhenVulkanFails) {
  UMWELT_REQUIRE_FAULT_INJECTION();
  REQUIRE_OR_SKIP(Backend::vulkan);
  REQUIRE_OR_SKIP(Backend::opencl);
  ContextOptions o;
  o.backend = "auto";
  o.allow_software_devices = true;
  o.fail = "vulkan";
  Context c(o);
  EXPECT_EQ(c.backend(), Backend::opencl);
  EXPECT_NE(c.fallback_reason().find("vulkan backend fails to start"), std::string::npos) << c.fallback_reason();
  o.fail = "vulkan:reduce";  // a family that does not build counts the same
  Context d(o);
  EXPECT_EQ(d.backend(), Backend::opencl);
  EXPECT_NE(d.fallback_reason().find("`reduce`"), std::string::npos) << d.fallback_reason();
}

TEST(Fallback, AutoFallsBackToCpuWhenAKernelFailsToBuild) {
  UMWELT_REQUIRE_FAULT_INJECTION();
  REQUIRE_OR_SKIP(Backend::vulkan);
  ContextOptions o;
  o.backend = "auto";
  o.allow_software_devices = true;
  o.fail = "vulkan:scatter_add,opencl:scatter_add";
  Context c(o);
  EXPECT_EQ(c.backend(), Backend::cpu);
  EXPECT_NE(c.fallback_reason().find("scatter_add"), std::string::npos) << c.fallback_reason();
  Tensor t = c.tensor(DType::f32, {10});  // and everything runs on cpu
  ops::fill(c, t, 2.f);
  EXPECT_EQ(t.download<float>()[9], 2.f);
}

TEST(Fallback, AutoTakesASoftwareDeviceOnlyWhenAllowed) {
  bool gpu = false;
  for (const auto& r : discover_devices())
    for (const auto& d : r.devices) gpu |= d.is_gpu() && r.backend != Backend::cpu;
  ContextOptions o;
  o.backend = "auto";
  Context plain(o);
  if (!gpu) {
    EXPECT_EQ(plain.backend(), Backend::cpu);
    EXPECT_TRUE(plain.fallback_reason().empty()) << plain.fallback_reason();
  }
  REQUIRE_OR_SKIP(Backend::vulkan);
  o.allow_software_devices = true;
  Context soft(o);
  EXPECT_EQ(soft.backend(), gpu ? soft.backend() : Backend::vulkan);
  EXPECT_TRUE(soft.fallback_reason().empty()) << soft.fallback_reason();
}

TEST(Fallback, EnvironmentChoosesTheBackend) {
  ::setenv("UMWELT_BACKEND", "cpu", 1);
  Context c;
  EXPECT_EQ(c.backend(), Backend::cpu);
  ::unsetenv("UMWELT_BACKEND");
  UMWELT_REQUIRE_FAULT_INJECTION();
  ::setenv("UMWELT_BACKEND", "opencl", 1);
  ::setenv("UMWELT_FAIL", "opencl", 1);
  EXPECT_THROW(Context(), Error);
  ::unsetenv("UMWELT_FAIL");
  ::unsetenv("UMWELT_BACKEND");
}

// Fault injection exists only in builds configured for tests: a production
// build ignores UMWELT_FAIL and refuses ContextOptions::fail.
TEST(Fallback, FaultInjectionOnlyInTestBuilds) {
  ::setenv("UMWELT_FAIL", "cpu", 1);
  ContextOptions o;
  o.backend = "cpu";
  if (fault_injection_enabled()) {
    expect_error(o, ErrorCode::backend_unavailable, {"fault injection"});
  } else {
    Context c(o);
    EXPECT_EQ(c.backend(), Backend::cpu);
    o.fail = "alloc:1";
    expect_error(o, ErrorCode::invalid_argument, {"no fault injection", "UMWELT_TEST_HOOKS"});
  }
  ::unsetenv("UMWELT_FAIL");
}

// Numbers in the environment are whole, unsigned and in range: "-5" once wrapped to 2^64 - 5.
TEST(Fallback, NumericEnvironmentVariablesAreParsedStrictly) {
  const std::vector<std::pair<const char*, std::vector<const char*>>> cases = {
      {"UMWELT_MEMORY_BUDGET", {"-5", "0x10", "12abc", " 7", "+3", "", "99999999999999999999999"}},
      {"UMWELT_THREADS", {"-1", "1.5", "5000"}},
      {"UMWELT_DEVICE", {"-1", "two", "100000"}},
      {"UMWELT_WORK_GROUP", {"-64", "1e3", "131072"}},
  };
  for (const auto& [name, values] : cases)
    for (const char* v : values) {
      if (!*v && std::string(name) == "UMWELT_MEMORY_BUDGET") continue;  // empty means unset
      ::setenv(name, v, 1);
      ContextOptions o;
      o.backend = "cpu";
      expect_error(o, ErrorCode::invalid_argument, {name});
      ::unsetenv(name);
    }
  ::setenv("UMWELT_THREADS", "2", 1);
  ::setenv("UMWELT_MEMORY_BUDGET", "123456789", 1);
  ContextOptions o;
  o.backend = "cpu";
  Context c(o);
  EXPECT_EQ(c.memory_budget(), 123456789u);
  ::unsetenv("UMWELT_THREADS");
  ::unsetenv("UMWELT_MEMORY_BUDGET");
  o.threads = -1;
  expect_error(o, ErrorCode::invalid_argument, {"threads"});
}

TEST(Fallback, BadOptionsAreClearErrors) {
  ContextOptions o;
  o.backend = "cuda";
  expect_error(o, ErrorCode::invalid_argument, {"`cuda`", "auto, cpu, opencl, vulkan"});
  o = {};
  o.backend = "cpu";
  o.fail = "gpu:everything:now";
  o.fail = "nonsense";
  expect_error(o, ErrorCode::invalid_argument, {"UMWELT_FAIL", "nonsense"});
  o = {};
  o.backend = "cpu";
  o.work_group_size = 100;
  expect_error(o, ErrorCode::invalid_argument, {"power of two"});
  o = {};
  o.backend = "cpu";
  o.device_index = 3;
  expect_error(o, ErrorCode::backend_unavailable, {"index 3"});
  REQUIRE_OR_SKIP(Backend::opencl);
  o.backend = "opencl";
  o.device_index = 99;
  expect_error(o, ErrorCode::backend_unavailable, {"index 99"});
}

TEST(Fallback, ThreadCountIsHonoured) {
  ContextOptions o;
  o.backend = "cpu";
  o.threads = 1;
  Context one(o);
  EXPECT_EQ(one.device().compute_units, 1u);
  auto x = random_floats(200000, 4);
  Tensor in = one.tensor(DType::f32, {x.size()}), s = one.tensor(DType::f32, {1});
  in.upload(x);
  ops::reduce(one, ops::ReduceOp::sum, in, s);
  const auto ref = naive::sum(x);
  EXPECT_NEAR(s.download<float>()[0], ref.sum, 48 * kEps32 * ref.abs_sum);
}

// The work-group size is a per-device tunable: a specialisation constant on
// Vulkan, a -D build option on OpenCL. Every backend computes the same with 64.
TEST(Fallback, WorkGroupSizeOverrideOnEveryBackend) {
  auto x = random_floats(100000, 6);
  const auto ref = naive::sum(x);
  for (const auto& p : all_devices()) {
    ContextOptions o;
    o.backend = std::string(to_string(p.backend));
    o.device_index = p.index;
    o.work_group_size = 64;
    Context c(o);
    EXPECT_EQ(c.work_group_size(), 64u);
    Tensor in = c.tensor(DType::f32, {x.size()}), s = c.tensor(DType::f32, {1}), a = c.tensor(DType::u32, {1});
    in.upload(x);
    ops::reduce(c, ops::ReduceOp::sum, in, s);
    ops::reduce(c, ops::ReduceOp::argmax, in, a);
    EXPECT_NEAR(s.download<float>()[0], ref.sum, 48 * kEps32 * ref.abs_sum) << p.name;
    EXPECT_EQ(a.download<std::uint32_t>()[0], naive::argmax(x)) << p.name;
  }
}

}  // namespace
}  // namespace umwelt::test
