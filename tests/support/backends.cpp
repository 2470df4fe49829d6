#include "support/backends.hpp"

#include <cstdlib>
#include <map>
#include <memory>
#include <sstream>

namespace umwelt::test {

std::vector<DeviceParam> all_devices() {
  std::vector<DeviceParam> out;
  for (const auto& report : discover_devices())
    for (const auto& d : report.devices)
      out.push_back({report.backend, d.index, std::string(to_string(report.backend)) + "_" + std::to_string(d.index)});
  return out;
}

Context& context_for(const DeviceParam& p) {
  static std::map<std::string, std::unique_ptr<Context>> contexts;
  auto& slot = contexts[p.name];
  if (!slot) {
    ContextOptions o;
    o.backend = std::string(to_string(p.backend));
    o.device_index = p.index;
    slot = std::make_unique<Context>(o);
  }
  return *slot;
}

std::vector<std::string> required_backends() {
  std::vector<std::string> out;
  const char* env = std::getenv("UMWELT_REQUIRE_BACKENDS");
  if (!env) return out;
  std::stringstream ss(env);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

bool peers_required() {
  const char* env = std::getenv("UMWELT_REQUIRE_PEERS");
  return env && std::string(env) == "1";
}

bool test_hooks_required() {
  const char* env = std::getenv("UMWELT_REQUIRE_TEST_HOOKS");
  return env && std::string(env) == "1";
}

std::string param_name(const testing::TestParamInfo<DeviceParam>& info) { return info.param.name; }

}  // namespace umwelt::test
