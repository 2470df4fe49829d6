#pragma once
// What the simulator and recording tests share: scratch folders under the
// temporary directory (removed when the test program exits) and file bytes.
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

namespace umwelt::test {

inline std::filesystem::path temp_dir(const std::string& name) {
  namespace fs = std::filesystem;
  struct Cleanup {
    std::vector<fs::path> dirs;
    ~Cleanup() {
      std::error_code ec;
      for (const auto& d : dirs) fs::remove_all(d, ec);
    }
  };
  static Cleanup cleanup;
  const fs::path d = fs::temp_directory_path() / ("umwelt_sim_test_" + std::to_string(::getpid()) + "_" + name);
  if (std::find(cleanup.dirs.begin(), cleanup.dirs.end(), d) == cleanup.dirs.end()) {
    fs::remove_all(d);
    cleanup.dirs.push_back(d);
  }
  fs::create_directories(d);
  return d;
}

inline std::string bytes_of(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace umwelt::test
