// The cgroup memory limit behind the cpu device's memory: fake cgroup trees
// (v1, v2, nested, "max", garbage, a container's own subtree), and the real one.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "cgroup.hpp"
#include "umwelt/umwelt.hpp"

namespace umwelt::test {
namespace {
namespace fs = std::filesystem;
using detail::read_cgroup_memory;

constexpr const char* kV2Mount = "30 23 0:26 / /sys/fs/cgroup rw,nosuid - cgroup2 cgroup2 rw,nsdelegate\n";
constexpr const char* kV1Mount = "36 32 0:33 / /sys/fs/cgroup/memory rw,relatime - cgroup cgroup rw,memory\n";
constexpr const char* kOther = "22 1 8:1 / / rw,relatime shared:1 - ext4 /dev/sda1 rw\n"
                               "33 32 0:30 / /sys/fs/cgroup/cpu rw,relatime - cgroup cgroup rw,cpu\n";

// A fake root: /proc/self/{cgroup,mountinfo} and whatever files `files` names.
class FakeRoot {
 public:
  explicit FakeRoot(const std::string& name)
      : root_(fs::temp_directory_path() / ("umwelt-cgroup-test-" + name + "-" + std::to_string(::getpid()))) {
    fs::remove_all(root_);
  }
  ~FakeRoot() { fs::remove_all(root_); }
  FakeRoot& file(const std::string& path, const std::string& text) {
    const fs::path p = root_ / path.substr(1);
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return *this;
  }
  std::string str() const { return root_.string(); }

 private:
  fs::path root_;
};

TEST(Cgroup, V2TakesTheSmallestLimitUpTheHierarchy) {
  FakeRoot r("v2");
  r.file("/proc/self/cgroup", "0::/user.slice/app.scope\n")
      .file("/proc/self/mountinfo", std::string(kOther) + kV2Mount)
      .file("/sys/fs/cgroup/user.slice/app.scope/memory.max", "max\n")
      .file("/sys/fs/cgroup/user.slice/app.scope/memory.current", "12345\n")
      .file("/sys/fs/cgroup/user.slice/memory.max", "2147483648\n");
  auto m = read_cgroup_memory(r.str());
  ASSERT_TRUE(m.limit);
  EXPECT_EQ(*m.limit, 2147483648u);
  EXPECT_EQ(m.source, "cgroup v2 /sys/fs/cgroup/user.slice/memory.max");
  ASSERT_TRUE(m.usage);
  EXPECT_EQ(*m.usage, 12345u);

  // The leaf smaller than its parent: the leaf's limit.
  r.file("/sys/fs/cgroup/user.slice/app.scope/memory.max", "1048576\n");
  m = read_cgroup_memory(r.str());
  ASSERT_TRUE(m.limit);
  EXPECT_EQ(*m.limit, 1048576u);
  EXPECT_EQ(m.source, "cgroup v2 /sys/fs/cgroup/user.slice/app.scope/memory.max");
}

TEST(Cgroup, MaxEverywhereIsNoLimit) {
  FakeRoot r("v2max");
  r.file("/proc/self/cgroup", "0::/a/b\n")
      .file("/proc/self/mountinfo", kV2Mount)
      .file("/sys/fs/cgroup/a/b/memory.max", "max\n")
      .file("/sys/fs/cgroup/a/memory.max", "max\n");
  const auto m = read_cgroup_memory(r.str());
  EXPECT_FALSE(m.limit);
  EXPECT_EQ(m.source, "");
}

TEST(Cgroup, GarbageIsIgnored) {
  FakeRoot r("garbage");
  r.file("/proc/self/cgroup", "garbage line\n0::/a/b/c\n")
      .file("/proc/self/mountinfo", std::string("not a mount line\n") + kV2Mount)
      .file("/sys/fs/cgroup/a/b/c/memory.max", "12abc\n")
      .file("/sys/fs/cgroup/a/b/memory.max", "-5\n")
      .file("/sys/fs/cgroup/a/memory.max", "99999999999999999999999\n")
      .file("/sys/fs/cgroup/memory.max", "\n");
  EXPECT_FALSE(read_cgroup_memory(r.str()).limit);
  r.file("/sys/fs/cgroup/a/memory.max", "4096\n");
  const auto m = read_cgroup_memory(r.str());
  ASSERT_TRUE(m.limit);
  EXPECT_EQ(*m.limit, 4096u);
  // Nothing at all: no limit, no throw.
  FakeRoot empty("empty");
  EXPECT_FALSE(read_cgroup_memory(empty.str()).limit);
  EXPECT_FALSE(read_cgroup_memory(empty.str()).usage);
}

TEST(Cgroup, V1UsesTheMemoryControllersMount) {
  FakeRoot r("v1");
  r.file("/proc/self/cgroup", "5:cpu,cpuacct:/docker/abc\n4:memory:/docker/abc\n0::/\n")
      .file("/proc/self/mountinfo", std::string(kOther) + kV1Mount)
      .file("/sys/fs/cgroup/memory/docker/abc/memory.limit_in_bytes", "9223372036854771712\n")
      .file("/sys/fs/cgroup/memory/docker/abc/memory.usage_in_bytes", "777\n")
      .file("/sys/fs/cgroup/memory/docker/memory.limit_in_bytes", "536870912\n")
      .file("/sys/fs/cgroup/memory/memory.limit_in_bytes", "9223372036854771712\n")
      // A cpu controller's file named like the memory one is not read.
      .file("/sys/fs/cgroup/cpu/docker/abc/memory.limit_in_bytes", "1\n");
  const auto m = read_cgroup_memory(r.str());
  ASSERT_TRUE(m.limit);
  EXPECT_EQ(*m.limit, 536870912u);
  EXPECT_EQ(m.source, "cgroup v1 /sys/fs/cgroup/memory/docker/memory.limit_in_bytes");
  ASSERT_TRUE(m.usage);
  EXPECT_EQ(*m.usage, 777u);
}

TEST(Cgroup, AContainerSeesItsOwnSubtreeAtTheMount) {
  // The mount's root is the container's cgroup: its files are at the mount point itself.
  FakeRoot r("v1sub");
  r.file("/proc/self/cgroup", "4:memory:/docker/abc\n")
      .file("/proc/self/mountinfo", "36 32 0:33 /docker/abc /sys/fs/cgroup/memory ro - cgroup cgroup rw,memory\n")
      .file("/sys/fs/cgroup/memory/memory.limit_in_bytes", "3000000000\n");
  auto m = read_cgroup_memory(r.str());
  ASSERT_TRUE(m.limit);
  EXPECT_EQ(*m.limit, 3000000000u);
  EXPECT_EQ(m.source, "cgroup v1 /sys/fs/cgroup/memory/memory.limit_in_bytes");
  // The same for v2 (a cgroup namespace shows "0::/").
  FakeRoot v2("v2sub");
  v2.file("/proc/self/cgroup", "0::/\n").file("/proc/self/mountinfo", kV2Mount).file("/sys/fs/cgroup/memory.max", "7000\n");
  m = read_cgroup_memory(v2.str());
  ASSERT_TRUE(m.limit);
  EXPECT_EQ(*m.limit, 7000u);
}

TEST(Cgroup, HybridTakesTheSmallerOfBoth) {
  FakeRoot r("hybrid");
  r.file("/proc/self/cgroup", "4:memory:/x\n0::/x\n")
      .file("/proc/self/mountinfo", std::string(kV1Mount) +
                                        "42 32 0:39 / /sys/fs/cgroup/unified rw,relatime - cgroup2 cgroup2 rw\n")
      .file("/sys/fs/cgroup/unified/x/memory.max", "8000\n")
      .file("/sys/fs/cgroup/memory/x/memory.limit_in_bytes", "5000\n");
  const auto m = read_cgroup_memory(r.str());
  ASSERT_TRUE(m.limit);
  EXPECT_EQ(*m.limit, 5000u);
  EXPECT_EQ(m.source, "cgroup v1 /sys/fs/cgroup/memory/x/memory.limit_in_bytes");
}

// This machine: whatever cgroup the process is in, the cpu device reports the
// smaller of physical memory and its limit, and says which.
TEST(Cgroup, TheCpuDeviceReportsTheRealLimit) {
  const std::uint64_t physical = std::uint64_t(::sysconf(_SC_PHYS_PAGES)) * std::uint64_t(::sysconf(_SC_PAGESIZE));
  const auto real = read_cgroup_memory();
  const HostMemory host = host_memory();
  if (real.limit && *real.limit < physical) {
    EXPECT_EQ(host.total, *real.limit);
    EXPECT_EQ(host.source, real.source);
  } else {
    EXPECT_EQ(host.total, physical);
    EXPECT_EQ(host.source, "physical memory");
  }
  EXPECT_LE(host.available, host.total);
  EXPECT_GT(host.available, 0u);
  // A v1 memory controller always has a limit file (the root's is a huge number).
  std::ifstream mounts("/proc/self/mountinfo");
  std::string line;
  bool v1_memory = false;
  while (std::getline(mounts, line))
    v1_memory |= line.find(" - cgroup ") != std::string::npos && line.find(",memory") != std::string::npos;
  if (v1_memory) {
    EXPECT_TRUE(real.limit);
  }
  for (const auto& report : discover_devices()) {
    for (const auto& d : report.devices) {
      if (d.backend != Backend::cpu) continue;
      EXPECT_EQ(d.global_memory, host.total);
      EXPECT_EQ(d.memory_source, host.source);
    }
  }
}

}  // namespace
}  // namespace umwelt::test
