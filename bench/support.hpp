#pragma once
// What every benchmark program shares: the devices to run on, one Context per
// device for the whole run, medians, and the thread count of umwelt and peer.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "umwelt/umwelt.hpp"

namespace umwelt::bench {

struct Device {
  std::string label;  // "cpu_0", "opencl_0", ...
  ContextOptions options;
  DeviceInfo info;
};

// Every device discovery finds; `threads` > 0 sets the cpu backend's threads.
inline std::vector<Device> devices(int threads = 0) {
  std::vector<Device> out;
  for (const auto& r : discover_devices())
    for (const auto& d : r.devices) {
      ContextOptions o;
      o.backend = std::string(to_string(r.backend));
      o.device_index = d.index;
      if (threads > 0) o.threads = threads;
      out.push_back({o.backend + "_" + std::to_string(d.index), o, d});
    }
  return out;
}

// One context per device for the whole run, so kernels are built once.
inline Context& context(const Device& d) {
  static std::map<std::string, std::unique_ptr<Context>> contexts;
  auto& slot = contexts[d.label];
  if (!slot) slot = std::make_unique<Context>(d.options);
  return *slot;
}

// The CPU's model name, for the machine line of a report.
inline std::string cpu_name() {
  for (const auto& r : discover_devices())
    if (r.backend == Backend::cpu && !r.devices.empty()) return r.devices[0].name;
  return "?";
}

inline double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// UMWELT_THREADS, else `fallback` (0: every hardware thread).
inline int threads_from_env(int fallback = 0) {
  if (const char* e = std::getenv("UMWELT_THREADS"); e && std::atoi(e) > 0) return std::atoi(e);
  return fallback > 0 ? fallback : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// Runs a peer script that speaks the JSON lines of tools/bench_torch.py /
// bench_onnx.py: returns the median ms of its (last) "best" line, or -1, and its
// "config" (or "skip") line in `config`.
inline double run_peer(const std::string& cmd, std::string& config) {
  std::fprintf(stderr, "bench: running the peer: %s\n", cmd.c_str());
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  double best = -1;
  char buf[8192];
  while (std::fgets(buf, sizeof buf, p)) {
    const std::string line = buf;
    if (line.find("\"type\": \"config\"") != std::string::npos) config = line.substr(0, line.size() - 1);
    if (line.find("\"type\": \"skip\"") != std::string::npos) config = line.substr(0, line.size() - 1);
    if (line.find("\"type\": \"best\"") == std::string::npos) continue;
    const auto at = line.find("\"median_ms\": ");
    if (at != std::string::npos) best = std::atof(line.c_str() + at + 13);
  }
  pclose(p);
  return best;
}

}  // namespace umwelt::bench
