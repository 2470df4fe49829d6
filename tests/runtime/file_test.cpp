// OutputFile (umwelt/file.hpp): a write that fails anywhere (a full device, a
// file-size limit half-way) throws naming the file and the cause, leaves no
// temporary file and leaves an existing target as it was.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <sstream>

#include "support/write_faults.hpp"
#include "umwelt/file.hpp"

namespace umwelt::test {
namespace {
namespace fs = std::filesystem;

TEST(OutputFile, WritesAndReplaces) {
  const fs::path d = fresh_folder("replace");
  const std::string p = (d / "a.bin").string();
  write_file(p, "first");
  write_file(p, "second, longer");
  EXPECT_EQ(slurp(p), "second, longer");
  EXPECT_EQ(names_in(d), std::set<std::string>{"a.bin"});
}

TEST(OutputFile, StreamSeeksLikeAFile) {  // what OpenVDB's seekable archive writer needs
  const fs::path d = fresh_folder("seek");
  OutputFile f((d / "s.bin").string());
  std::ostream& os = f.stream();
  os << "0123456789";
  const auto at = os.tellp();
  EXPECT_EQ(static_cast<long long>(at), 10);
  os.seekp(2);
  os << "ab";
  os.seekp(at);
  os << std::string(200000, 'z');  // past the buffer
  f.commit();
  const std::string s = slurp(d / "s.bin");
  EXPECT_EQ(s.substr(0, 10), "01ab456789");
  EXPECT_EQ(s.size(), 200010u);
}

TEST(OutputFile, FullDeviceThroughASymlinkThrowsAndLeavesIt) {
  const fs::path d = fresh_folder("full");
  fs::create_symlink("/dev/full", d / "out.bin");
  const std::string p = (d / "out.bin").string();
  expect_write_error([&] { write_file(p, std::string(100, 'x')); }, p, "No space left on device");
  EXPECT_TRUE(fs::is_symlink(d / "out.bin"));  // the device is not replaced by a file
  EXPECT_EQ(names_in(d), std::set<std::string>{"out.bin"});
  expect_write_error([&] { write_file("/dev/full", "x"); }, "/dev/full", "No space left on device");
}

TEST(OutputFile, FileSizeLimitHalfWayKeepsTheOldFile) {
  const fs::path d = fresh_folder("limit");
  const std::string p = (d / "keep.bin").string();
  write_file(p, "the old contents");
  ::chmod(p.c_str(), 0640);
  {
    FileSizeLimit limit(100000);
    expect_write_error([&] { write_file(p, std::string(300000, 'n')); }, p, "File too large");
    OutputFile f(p);  // through the stream, too
    expect_write_error([&] { f.stream() << std::string(300000, 'n'); }, p, "File too large");
    expect_write_error([&] { f.commit(); }, p, "File too large");
  }
  EXPECT_EQ(slurp(p), "the old contents");
  EXPECT_EQ(names_in(d), std::set<std::string>{"keep.bin"});
  write_file(p, "new");  // a replacement keeps the permissions
  struct stat st {};
  ASSERT_EQ(::stat(p.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);
}

TEST(OutputFile, NotCommittedLeavesNothing) {
  const fs::path d = fresh_folder("abandon");
  {
    OutputFile f((d / "never.bin").string());
    f.write("some bytes");
  }
  EXPECT_TRUE(names_in(d).empty());
}

TEST(OutputFile, SymlinkToAFileStaysAndItsFileIsReplaced) {
  const fs::path d = fresh_folder("link");
  write_file((d / "real.bin").string(), "old");
  fs::create_symlink("real.bin", d / "link.bin");
  write_file((d / "link.bin").string(), "new");
  EXPECT_TRUE(fs::is_symlink(d / "link.bin"));
  EXPECT_EQ(slurp(d / "real.bin"), "new");
  EXPECT_EQ(names_in(d), (std::set<std::string>{"link.bin", "real.bin"}));
}

TEST(OutputFile, FoldersAreCheckedBeforeAnythingIsComputed) {
  const fs::path d = fresh_folder("folders");
  write_file((d / "file").string(), "x");
  expect_write_error([&] { check_writable_folder((d / "file" / "sub").string()); }, (d / "file" / "sub").string(),
                     "cannot create the folder");
  expect_write_error([&] { check_writable_file((d / "missing" / "y.npy").string()); }, "missing", "does not exist");
  expect_write_error([&] { check_writable_file(d.string()); }, d.string(), "is a folder");
  expect_write_error([&] { write_file(d.string(), "x"); }, d.string(), "is a folder");
  check_writable_folder((d / "new" / "deeper").string());
  EXPECT_TRUE(fs::is_directory(d / "new" / "deeper"));
  EXPECT_TRUE(names_in(d / "new" / "deeper").empty());
  check_writable_file((d / "y.npy").string());
  check_writable_file("/dev/full");  // a device is written in place: where it fails, the write says so
  EXPECT_EQ(names_in(d), (std::set<std::string>{"file", "new"}));
}

}  // namespace
}  // namespace umwelt::test
