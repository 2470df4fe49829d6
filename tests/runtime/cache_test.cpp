// The on-disk kernel caches: entries are verified on read, written
// atomically, and a corrupt entry is rebuilt rather than trusted.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <thread>

#include "cache.hpp"
#include "registry.hpp"
#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {
namespace fs = std::filesystem;
using detail::DiskCache;

fs::path fresh_dir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("umwelt-cache-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::vector<unsigned char> read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

void write_file(const fs::path& p, const std::vector<unsigned char>& d) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(d.data()), static_cast<std::streamsize>(d.size()));
}

std::vector<fs::path> entries(const fs::path& dir) {
  std::vector<fs::path> out;
  if (fs::exists(dir))
    for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path());
  return out;
}

TEST(DiskCache, RoundTripAndRejection) {
  const fs::path dir = fresh_dir("roundtrip");
  DiskCache cache(dir.string(), "t");
  const std::vector<unsigned char> payload = {1, 2, 3, 4, 5, 250};
  EXPECT_FALSE(cache.read("key").has_value());
  ASSERT_TRUE(cache.write("key", payload));
  EXPECT_EQ(cache.read("key").value(), payload);
  EXPECT_FALSE(cache.read("other key").has_value());

  const fs::path file = cache.path_for("key");
  auto bytes = read_file(file);
  auto flipped = bytes;
  flipped[flipped.size() - 2] ^= 0x40;  // payload byte: checksum mismatch
  write_file(file, flipped);
  EXPECT_FALSE(cache.read("key").has_value());
  write_file(file, std::vector<unsigned char>(bytes.begin(), bytes.end() - 1));  // truncated
  EXPECT_FALSE(cache.read("key").has_value());
  write_file(file, {});
  EXPECT_FALSE(cache.read("key").has_value());
  // An entry stored under another key (a hash collision) is not returned.
  write_file(file, bytes);
  fs::copy_file(file, cache.path_for("key2"), fs::copy_options::overwrite_existing);
  EXPECT_FALSE(cache.read("key2").has_value());
  EXPECT_TRUE(cache.read("key").has_value());
}

TEST(DiskCache, ParallelWritersNeverExposeAPartialEntry) {
  const fs::path dir = fresh_dir("parallel");
  DiskCache cache(dir.string(), "t");
  std::vector<std::vector<unsigned char>> payloads;
  for (int w = 0; w < 4; ++w) payloads.emplace_back(std::size_t(20000 + 7919 * w), static_cast<unsigned char>(w + 1));
  std::atomic<bool> stop{false};
  std::atomic<int> reads{0}, bad{0};
  std::vector<std::thread> threads;
  for (int w = 0; w < 4; ++w)
    threads.emplace_back([&, w] {
      for (int i = 0; i < 30; ++i) cache.write("shared", payloads[static_cast<std::size_t>(w)]);
    });
  std::thread reader([&] {
    while (!stop) {
      if (auto r = cache.read("shared")) {
        ++reads;
        bool known = false;
        for (const auto& p : payloads) known |= *r == p;
        bad += !known;
      }
    }
  });
  for (auto& t : threads) t.join();
  stop = true;
  reader.join();
  EXPECT_EQ(bad.load(), 0);
  EXPECT_GT(reads.load(), 0);
  for (const auto& e : entries(dir / "t")) EXPECT_EQ(e.extension(), ".bin") << "left behind: " << e;
}

// The bytes of an entry as an older or forged writer would lay them out: a
// consistent envelope (magic, key, payload length) whose MAC the writer could
// not compute without the owner's secret.
std::vector<unsigned char> forged_entry(const std::string& key, const std::vector<unsigned char>& payload) {
  std::vector<unsigned char> out = {'U', 'M', 'W', 'C', 'A', 'C', 'H', '2'};
  auto put = [&](std::uint64_t v) {
    for (int i = 0; i < 8; ++i) out.push_back(static_cast<unsigned char>(v >> (8 * i)));
  };
  put(key.size());
  out.insert(out.end(), key.begin(), key.end());
  put(payload.size());
  out.insert(out.end(), payload.begin(), payload.end());
  const std::uint64_t sum = detail::fnv1a64(payload.data(), payload.size());
  for (int i = 0; i < 32; ++i) out.push_back(static_cast<unsigned char>(sum >> (8 * (i % 8))));
  return out;
}

TEST(DiskCache, EntriesTheLibraryDidNotWriteAreRejected) {
  const fs::path dir = fresh_dir("forged");
  DiskCache cache(dir.string(), "t");
  const std::vector<unsigned char> payload(1000, 7);
  ASSERT_TRUE(cache.write("key", payload));
  // A consistent envelope around a truncated payload (what crashed PoCL) is not trusted.
  write_file(cache.path_for("key"), forged_entry("key", std::vector<unsigned char>(payload.begin(), payload.begin() + 300)));
  EXPECT_FALSE(cache.read("key").has_value());
  // Nor is the old format with its (unkeyed) checksum.
  auto old = forged_entry("key", payload);
  old[7] = '1';
  write_file(cache.path_for("key"), old);
  EXPECT_FALSE(cache.read("key").has_value());
  // A secret others may read is no secret: the cache is not used.
  ASSERT_TRUE(cache.write("key", payload));
  fs::permissions(dir / "secret", fs::perms::group_read, fs::perm_options::add);
  EXPECT_FALSE(cache.read("key").has_value());
  EXPECT_NE(cache.disabled_reason().find("secret"), std::string::npos) << cache.disabled_reason();
}

TEST(DiskCache, SpecialFilesAreAbsentNotAHangOrAnError) {
  const fs::path dir = fresh_dir("special");
  DiskCache cache(dir.string(), "t");
  ASSERT_TRUE(cache.write("seed", {1, 2, 3}));  // directories and the secret exist
  const std::string fifo = cache.path_for("fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_FALSE(cache.read("fifo").has_value());  // would block forever on open or read
  fs::create_symlink("/dev/zero", cache.path_for("zero"));
  EXPECT_FALSE(cache.read("zero").has_value());  // would read without bound
  fs::create_directory(cache.path_for("dir"));
  EXPECT_FALSE(cache.read("dir").has_value());  // threw basic_filebuf::underflow before
  EXPECT_FALSE(cache.write("dir", {4}));        // cannot replace a directory
  // A file far beyond the cap is refused from its size alone (sparse: nothing to read).
  const std::string big = cache.path_for("big");
  write_file(big, {'U', 'M', 'W'});
  fs::resize_file(big, DiskCache::kMaxEntryBytes + 1);
  EXPECT_FALSE(cache.read("big").has_value());
  EXPECT_EQ(cache.read("seed").value(), (std::vector<unsigned char>{1, 2, 3}));
}

TEST(DiskCache, DirectoriesAndEntriesOfOtherUsersAreNotTrusted) {
  const fs::path dir = fresh_dir("owners");
  DiskCache cache(dir.string(), "t");
  ASSERT_TRUE(cache.write("key", {9, 9}));
  // An entry others may write is not read.
  fs::permissions(cache.path_for("key"), fs::perms::others_write, fs::perm_options::add);
  EXPECT_FALSE(cache.read("key").has_value());
  ASSERT_TRUE(cache.write("key", {9, 9}));  // replaced by a private one
  EXPECT_TRUE(cache.read("key").has_value());
  // A directory others may write: the cache is off, nothing read or written.
  fs::permissions(dir / "t", fs::perms::others_write, fs::perm_options::add);
  EXPECT_FALSE(cache.read("key").has_value());
  EXPECT_FALSE(cache.write("key2", {1}));
  EXPECT_NE(cache.disabled_reason().find("writable by other users"), std::string::npos) << cache.disabled_reason();
  fs::permissions(dir / "t", fs::perms::others_write, fs::perm_options::remove);
  EXPECT_TRUE(cache.read("key").has_value());
  if (::geteuid() != 0) GTEST_SKIP() << "changing owners needs root (CI runs as root)";
  // Owned by another user (nobody): an entry, then the whole directory.
  ASSERT_EQ(::chown(cache.path_for("key").c_str(), 65534, 65534), 0);
  EXPECT_FALSE(cache.read("key").has_value());
  ASSERT_TRUE(cache.write("key", {9, 9}));
  ASSERT_EQ(::chown((dir / "t").c_str(), 65534, 65534), 0);
  EXPECT_FALSE(cache.read("key").has_value());
  EXPECT_NE(cache.disabled_reason().find("belongs to uid 65534"), std::string::npos) << cache.disabled_reason();
}

// Restores one environment variable when it goes out of scope.
struct EnvGuard {
  std::string name;
  std::optional<std::string> old;
  explicit EnvGuard(std::string n) : name(std::move(n)) {
    if (const char* v = std::getenv(name.c_str())) old = v;
  }
  ~EnvGuard() {
    if (old)
      ::setenv(name.c_str(), old->c_str(), 1);
    else
      ::unsetenv(name.c_str());
  }
};

TEST(DiskCache, WithoutAHomeTheDefaultIsPrivateToTheUser) {
  EnvGuard a("UMWELT_CACHE_DIR"), b("XDG_CACHE_HOME"), c("HOME"), d("TMPDIR");
  const fs::path tmp = fresh_dir("home");
  ::unsetenv("UMWELT_CACHE_DIR");
  ::unsetenv("XDG_CACHE_HOME");
  ::unsetenv("HOME");
  ::setenv("TMPDIR", tmp.c_str(), 1);
  const fs::path root = tmp / ("umwelt-cache-" + std::to_string(::geteuid()));
  DiskCache cache("", "t");
  EXPECT_EQ(fs::path(cache.dir()), root / "t");
  ASSERT_TRUE(cache.write("key", {5}));
  struct stat st {};
  ASSERT_EQ(::stat(root.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 077, 0u) << "the per-user cache directory must be private";
  EXPECT_EQ(cache.read("key").value(), std::vector<unsigned char>{5});
  // Someone else's directory at that name (planted before we ran) is refused.
  fs::remove_all(root);
  fs::create_directories(root);
  fs::permissions(root, fs::perms::all);  // 0777, as a planted one would be
  DiskCache planted("", "t");
  EXPECT_FALSE(planted.write("key", {5}));
  EXPECT_FALSE(planted.read("key").has_value());
}

ContextOptions options(Backend b, const fs::path& dir) {
  ContextOptions o;
  o.backend = std::string(to_string(b));
  o.cache_dir = dir.string();
  return o;
}

bool sums_correctly(Context& c) {
  auto x = random_floats(50000, 9);
  Tensor in = c.tensor(DType::f32, {x.size()}), s = c.tensor(DType::f32, {1});
  in.upload(x);
  ops::reduce(c, ops::ReduceOp::sum, in, s);
  const auto ref = naive::sum(x);
  return std::abs(s.download<float>()[0] - ref.sum) <= 48 * kEps32 * ref.abs_sum;
}

bool have(Backend b) {
  for (const auto& r : discover_devices())
    if (r.backend == b) return !r.devices.empty();
  return false;
}

TEST(KernelCache, OpenClBinariesAreCachedAndCorruptOnesRebuilt) {
  if (!have(Backend::opencl)) GTEST_SKIP() << "no OpenCL device";
  const fs::path dir = fresh_dir("opencl");
  { Context c(options(Backend::opencl, dir)); }
  auto files = entries(dir / "opencl");
  const std::size_t families = detail::kernel_families().size();
  ASSERT_EQ(files.size(), families) << "one binary per kernel family";
  std::map<fs::path, std::vector<unsigned char>> bad;
  for (const auto& f : files) {
    bad[f] = read_file(f);
    for (std::size_t i = bad[f].size() / 2; i < bad[f].size() / 2 + 64 && i < bad[f].size(); ++i) bad[f][i] ^= 0x5a;
    write_file(f, bad[f]);
  }
  bad[files[0]] = {'U', 'M', 'W'};  // and one truncated to nothing useful
  write_file(files[0], bad[files[0]]);
  {
    Context c(options(Backend::opencl, dir));
    EXPECT_TRUE(sums_correctly(c));
  }
  // Every corrupt entry was replaced. Not by the same bytes as the first time:
  // PoCL's program binary changes with the state of its own kernel cache.
  for (const auto& f : files) EXPECT_NE(read_file(f), bad[f]) << f << " was not rebuilt";
  // ... and what replaced them is a binary the driver accepts and that computes correctly.
  {
    Context c(options(Backend::opencl, dir));
    EXPECT_TRUE(sums_correctly(c));
  }
  EXPECT_EQ(entries(dir / "opencl").size(), families);

  // A truncated binary inside a consistent envelope crashed PoCL on load; now it
  // never reaches the driver: the program is built from source and works.
  for (const auto& f : files) {
    const auto bytes = read_file(f);
    ASSERT_GT(bytes.size(), 16u);
    std::size_t key_len = 0;
    for (int i = 0; i < 8; ++i) key_len |= std::size_t{bytes[8 + static_cast<std::size_t>(i)]} << (8 * i);
    ASSERT_LT(16 + key_len + 8, bytes.size());
    const std::string key(bytes.begin() + 16, bytes.begin() + 16 + static_cast<std::ptrdiff_t>(key_len));
    const std::vector<unsigned char> binary(bytes.begin() + static_cast<std::ptrdiff_t>(16 + key_len + 8),
                                            bytes.end() - 32);
    write_file(f, forged_entry(key, std::vector<unsigned char>(binary.begin(), binary.begin() + binary.size() / 3)));
  }
  {
    Context c(options(Backend::opencl, dir));
    EXPECT_TRUE(sums_correctly(c));
  }

  // Build options are part of the key: another work-group size is another binary.
  ContextOptions o = options(Backend::opencl, dir);
  o.work_group_size = 64;
  {
    Context c(o);
    EXPECT_TRUE(sums_correctly(c));
  }
  EXPECT_EQ(entries(dir / "opencl").size(), 2 * families);
}

TEST(KernelCache, VulkanPipelineCacheIsPersistedAndCorruptOneIgnored) {
  if (!have(Backend::vulkan)) GTEST_SKIP() << "no Vulkan device";
  const fs::path dir = fresh_dir("vulkan");
  { Context c(options(Backend::vulkan, dir)); }
  auto files = entries(dir / "vulkan");
  ASSERT_EQ(files.size(), 1u);
  const auto good = read_file(files[0]);
  auto bad = good;
  for (std::size_t i = 8; i < bad.size(); i += 97) bad[i] ^= 0xff;
  write_file(files[0], bad);
  {
    Context c(options(Backend::vulkan, dir));
    EXPECT_TRUE(sums_correctly(c));
  }
  EXPECT_NE(read_file(files[0]), bad) << "the corrupt pipeline cache was not replaced";
  { Context c(options(Backend::vulkan, dir)); }  // and a valid one loads
}

}  // namespace
}  // namespace umwelt::test
