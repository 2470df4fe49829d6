#pragma once
// Which backends and devices the tests run on, and one shared Context per
// device per process (building kernels once, not once per test).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "umwelt/umwelt.hpp"

namespace umwelt::test {

struct DeviceParam {
  Backend backend;
  int index;
  std::string name;  // "cpu_0", "opencl_0", ...
};

// Every device discovery finds, cpu first.
std::vector<DeviceParam> all_devices();
// The shared context for a device (created on first use).
Context& context_for(const DeviceParam& p);
// Backends named in UMWELT_REQUIRE_BACKENDS (comma separated).
std::vector<std::string> required_backends();
// True when UMWELT_REQUIRE_PEERS=1: a missing peer fails instead of skipping.
bool peers_required();
// True when UMWELT_REQUIRE_TEST_HOOKS=1 (scripts/run-tests, CI): a build without
// fault injection fails the tests that need it instead of skipping them.
bool test_hooks_required();

std::string param_name(const testing::TestParamInfo<DeviceParam>& info);
// How gtest prints a device in failure messages.
inline void PrintTo(const DeviceParam& p, std::ostream* os) { *os << p.name; }

// Base fixture of the conformance suites: GetParam() is the device.
class BackendTest : public testing::TestWithParam<DeviceParam> {
 protected:
  Context& ctx() { return context_for(GetParam()); }
};

}  // namespace umwelt::test

// For tests of the failure paths: they need ContextOptions::fail, which only
// builds configured with -DUMWELT_TEST_HOOKS=ON have.
#define UMWELT_REQUIRE_FAULT_INJECTION()                                                          \
  do {                                                                                            \
    if (!umwelt::fault_injection_enabled()) {                                                     \
      if (umwelt::test::test_hooks_required())                                                    \
        FAIL() << "UMWELT_REQUIRE_TEST_HOOKS=1 but this build has no fault injection "            \
                  "(configure with -DUMWELT_TEST_HOOKS=ON)";                                      \
      GTEST_SKIP() << "this build has no fault injection (-DUMWELT_TEST_HOOKS=ON)";               \
    }                                                                                             \
  } while (0)

#define UMWELT_INSTANTIATE_BACKENDS(Suite) \
  INSTANTIATE_TEST_SUITE_P(Backends, Suite, testing::ValuesIn(umwelt::test::all_devices()), umwelt::test::param_name)
