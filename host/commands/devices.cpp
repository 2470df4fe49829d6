// `umwelt devices`: what discovery finds, and which device `auto` would use.
#include <cstdio>
#include <cstdlib>

#include "commands/commands.hpp"
#include "umwelt/umwelt.hpp"

namespace umwelt::cli {
namespace {
std::string mib(std::uint64_t bytes) { return std::to_string(bytes >> 20) + " MiB"; }
}  // namespace

int devices(const std::vector<std::string>& args) {
  if (!args.empty()) {
    std::fprintf(stderr, "umwelt devices: takes no arguments\n");
    return 2;
  }
  for (const auto& report : discover_devices()) {
    std::printf("%s:\n", std::string(to_string(report.backend)).c_str());
    if (report.devices.empty()) std::printf("  unavailable: %s\n", report.unavailable_reason.c_str());
    for (const auto& d : report.devices) {
      std::printf("  [%d] %s\n", d.index, d.name.c_str());
      std::printf("      type %s%s, compute units %s, memory %s, max buffer %s\n",
                  std::string(to_string(d.type)).c_str(), d.software ? " (software)" : "",
                  d.compute_units ? std::to_string(d.compute_units).c_str() : "n/a", mib(d.global_memory).c_str(),
                  mib(d.max_allocation).c_str());
      if (!d.memory_source.empty()) std::printf("      memory from %s\n", d.memory_source.c_str());
      std::printf("      max work-group %u, max groups %u, subgroup %s, fp16 %s\n", d.max_work_group,
                  d.max_group_count[0], d.subgroup_size ? std::to_string(d.subgroup_size).c_str() : "n/a",
                  d.fp16 ? "yes" : "no");
      std::printf("      driver %s\n", d.driver.c_str());
    }
  }
  ContextOptions opts;
  opts.backend = "auto";
  Context ctx(opts);
  std::printf("auto picks: %s device `%s`%s\n", std::string(to_string(ctx.backend())).c_str(), ctx.device().name.c_str(),
              ctx.fallback_reason().empty() ? "" : " (fell back; see above)");
  if (ctx.backend() == Backend::cpu && ctx.fallback_reason().empty())
    std::printf("  (no GPU found; software devices such as PoCL and lavapipe are used only when named, or with "
                "UMWELT_AUTO_SOFTWARE=1)\n");
  const char* fail = std::getenv("UMWELT_FAIL");
  if (fault_injection_enabled())
    std::printf("fault injection: on (a test build; UMWELT_FAIL=%s)\n", fail ? fail : "");
  else if (fail && *fail)
    std::printf("fault injection: off; UMWELT_FAIL is set and ignored (a production build; configure with "
                "-DUMWELT_TEST_HOOKS=ON for tests)\n");
  return 0;
}

}  // namespace umwelt::cli
