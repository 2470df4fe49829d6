// The on-disk kernel caches: entries are verified on read, written
// atomically, and a corrupt entry is rebuilt rather than trusted.
#include <filesystem>
#include <fstream>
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
