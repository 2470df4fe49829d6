// Cgroup memory limits (see cgroup.hpp).
#include "cgroup.hpp"

#include <fstream>
#include <sstream>
#include <vector>

namespace umwelt::detail {
namespace {

// A whole small file's first line, or nullopt when it cannot be read.
std::optional<std::string> first_line(const std::string& path) {
  std::ifstream f(path);
  std::string line;
  if (!f || !std::getline(f, line)) return std::nullopt;
  return line;
}

// A byte count as the kernel writes it: decimal digits only ("max" and garbage: nullopt).
std::optional<std::uint64_t> parse_bytes(const std::optional<std::string>& text) {
  if (!text || text->empty() || text->size() > 20) return std::nullopt;
  std::uint64_t v = 0;
  for (char c : *text) {
    if (c < '0' || c > '9') return std::nullopt;
    const std::uint64_t digit = std::uint64_t(c - '0');
    if (v > (UINT64_MAX - digit) / 10) return std::nullopt;
    v = v * 10 + digit;
  }
  return v;
}

struct Mount {
  std::string root;   // the part of the hierarchy mounted there
  std::string point;  // where
};

// The mount of the cgroup2 hierarchy (v2) or of the v1 hierarchy that has the
// memory controller, from /proc/self/mountinfo.
std::optional<Mount> find_mount(const std::string& mountinfo, bool v2) {
  std::ifstream f(mountinfo);
  std::string line;
  while (std::getline(f, line)) {
    // id parent major:minor root mount-point options [optional...] - fstype source super-options
    const std::size_t dash = line.find(" - ");
    if (dash == std::string::npos) continue;
    std::istringstream pre(line.substr(0, dash)), post(line.substr(dash + 3));
    std::string id, parent, dev, root, point, fstype, source, super;
    if (!(pre >> id >> parent >> dev >> root >> point) || !(post >> fstype >> source)) continue;
    post >> super;
    if (v2 && fstype == "cgroup2") return Mount{root, point};
    if (!v2 && fstype == "cgroup" && ("," + super + ",").find(",memory,") != std::string::npos)
      return Mount{root, point};
  }
  return std::nullopt;
}

// The process's cgroup path in the v2 hierarchy ("0::/path") or in the v1
// hierarchy with the memory controller ("N:memory,...:/path").
std::optional<std::string> find_cgroup(const std::string& proc_cgroup, bool v2) {
  std::ifstream f(proc_cgroup);
  std::string line;
  while (std::getline(f, line)) {
    const std::size_t a = line.find(':'), b = a == std::string::npos ? a : line.find(':', a + 1);
    if (b == std::string::npos) continue;
    const std::string controllers = line.substr(a + 1, b - a - 1), path = line.substr(b + 1);
    if (path.empty() || path[0] != '/') continue;
    if (v2 && line.compare(0, a, "0") == 0 && controllers.empty()) return path;
    if (!v2 && ("," + controllers + ",").find(",memory,") != std::string::npos) return path;
  }
  return std::nullopt;
}

// Walks from the process's cgroup up to the mount's top, keeping the smallest limit.
void read_hierarchy(const std::string& root, bool v2, CgroupMemory& out) {
  const auto mount = find_mount(root + "/proc/self/mountinfo", v2);
  const auto cgroup = find_cgroup(root + "/proc/self/cgroup", v2);
  if (!mount || !cgroup) return;
  // The mount shows the hierarchy from `mount->root` down (a container often sees
  // only its own subtree): the path below the mount is what follows that prefix.
  std::string rel = *cgroup;
  if (mount->root != "/" && rel.compare(0, mount->root.size(), mount->root) == 0) rel = rel.substr(mount->root.size());
  while (rel.size() > 1 && rel.back() == '/') rel.pop_back();
  if (rel == "/") rel.clear();
  const std::string top = root + mount->point;
  const char* limit_file = v2 ? "/memory.max" : "/memory.limit_in_bytes";
  const char* usage_file = v2 ? "/memory.current" : "/memory.usage_in_bytes";
  if (auto usage = parse_bytes(first_line(top + rel + usage_file)); usage && !out.usage) out.usage = usage;
  for (;;) {
    const std::string file = top + rel + limit_file;
    if (auto limit = parse_bytes(first_line(file)); limit && (!out.limit || *limit < *out.limit)) {
      out.limit = limit;
      out.source = (v2 ? "cgroup v2 " : "cgroup v1 ") + file.substr(root.size());
    }
    if (rel.empty()) break;
    rel.resize(rel.rfind('/'));
  }
}

}  // namespace

CgroupMemory read_cgroup_memory(const std::string& root) {
  CgroupMemory m;
  read_hierarchy(root, true, m);   // v2 (unified)
  read_hierarchy(root, false, m);  // v1 memory controller; a hybrid system may limit in either
  return m;
}

}  // namespace umwelt::detail
