#pragma once
// The memory limit of the cgroup this process runs in (v1 and v2). Inside a
// container the machine's physical memory is not what the process may use: the
// out-of-memory killer acts at the cgroup's limit, so the cpu device reports the
// smaller of the two.
#include <cstdint>
#include <optional>
#include <string>

namespace umwelt::detail {

struct CgroupMemory {
  std::optional<std::uint64_t> limit;  // the smallest limit from the process's cgroup up to the root
  std::optional<std::uint64_t> usage;  // what the process's own cgroup holds now
  std::string source;                  // the file the limit came from; empty when there is none
};

// Reads /proc/self/cgroup, /proc/self/mountinfo and the cgroup files they lead
// to, each path prefixed with `root` (tests pass a fake tree; "" is the real
// system). Never throws: files that are missing or hold garbage count as no limit.
CgroupMemory read_cgroup_memory(const std::string& root = "");

}  // namespace umwelt::detail
