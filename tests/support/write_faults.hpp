#pragma once
// Failed writes on purpose (umwelt/file.hpp): a folder whose target is a symlink
// to /dev/full (every write: ENOSPC), and a file-size limit (RLIMIT_FSIZE: every
// write past it fails with EFBIG) under which a writer runs out of room half-way.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "umwelt/error.hpp"

namespace umwelt::test {

// A fresh folder `name` under the system's temporary folder.
inline std::filesystem::path fresh_folder(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("umwelt-writes-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// The bytes of file `p` ("" where it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// The names in `dir`: a failed write must leave no temporary file behind.
inline std::set<std::string> names_in(const std::filesystem::path& dir) {
  std::set<std::string> s;
  for (const auto& e : std::filesystem::directory_iterator(dir)) s.insert(e.path().filename().string());
  return s;
}

// While alive, files may not grow past `bytes` (SIGXFSZ ignored: the write fails with EFBIG).
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    ::getrlimit(RLIMIT_FSIZE, &old_);
    rlimit l = old_;
    l.rlim_cur = bytes;
    ::setrlimit(RLIMIT_FSIZE, &l);
  }
  ~FileSizeLimit() {
    ::setrlimit(RLIMIT_FSIZE, &old_);
    std::signal(SIGXFSZ, old_handler_);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

 private:
  rlimit old_{};
  void (*old_handler_)(int) = SIG_DFL;
};

// Runs `f`; passes if it throws Error(io) whose message names `file` and holds `cause` (strerror's text).
template <class F>
void expect_write_error(F&& f, const std::string& file, const std::string& cause) {
  try {
    f();
    ADD_FAILURE() << "no error; expected a failed write of `" << file << "`: " << cause;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::io) << e.what();
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(cause), std::string::npos) << e.what();
  }
}

}  // namespace umwelt::test
