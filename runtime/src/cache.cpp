#include "cache.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

namespace umwelt::detail {
namespace fs = std::filesystem;
namespace {
constexpr char kMagic[8] = {'U', 'M', 'W', 'C', 'A', 'C', 'H', '1'};

std::string default_root() {
  if (const char* d = std::getenv("UMWELT_CACHE_DIR"); d && *d) return d;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/umwelt";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/umwelt";
  return (fs::temp_directory_path() / "umwelt-cache").string();
}

void put_u64(std::vector<unsigned char>& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<unsigned char>(v >> (8 * i)));
}
bool get_u64(const std::vector<unsigned char>& in, std::size_t& pos, std::uint64_t& v) {
  if (in.size() < pos + 8) return false;
  v = 0;
  for (int i = 0; i < 8; ++i) v |= std::uint64_t(in[pos + i]) << (8 * i);
  pos += 8;
  return true;
}
}  // namespace

std::uint64_t fnv1a64(const void* data, std::size_t bytes, std::uint64_t seed) {
  auto p = static_cast<const unsigned char*>(data);
  std::uint64_t h = seed;
  for (std::size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

DiskCache::DiskCache(const std::string& dir, const std::string& kind)
    : dir_((dir.empty() ? default_root() : dir) + "/" + kind) {}

std::string DiskCache::path_for(const std::string& key) const {
  return dir_ + "/" + hex64(fnv1a64(key.data(), key.size())) + ".bin";
}

std::optional<std::vector<unsigned char>> DiskCache::read(const std::string& key) const {
  std::ifstream f(path_for(key), std::ios::binary);
  if (!f) return std::nullopt;
  std::vector<unsigned char> all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (all.size() < sizeof kMagic || std::memcmp(all.data(), kMagic, sizeof kMagic) != 0) return std::nullopt;
  std::size_t pos = sizeof kMagic;
  std::uint64_t key_len = 0, payload_len = 0, checksum = 0;
  if (!get_u64(all, pos, key_len) || key_len != key.size() || all.size() < pos + key_len) return std::nullopt;
  if (std::memcmp(all.data() + pos, key.data(), key_len) != 0) return std::nullopt;  // a hash collision or stale key
  pos += key_len;
  if (!get_u64(all, pos, payload_len) || !get_u64(all, pos, checksum)) return std::nullopt;
  if (all.size() != pos + payload_len) return std::nullopt;
  if (fnv1a64(all.data() + pos, payload_len) != checksum) return std::nullopt;
  return std::vector<unsigned char>(all.begin() + static_cast<std::ptrdiff_t>(pos), all.end());
}

bool DiskCache::write(const std::string& key, const std::vector<unsigned char>& payload) const {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) return false;
  std::vector<unsigned char> out(kMagic, kMagic + sizeof kMagic);
  put_u64(out, key.size());
  out.insert(out.end(), key.begin(), key.end());
  put_u64(out, payload.size());
  put_u64(out, fnv1a64(payload.data(), payload.size()));
  out.insert(out.end(), payload.begin(), payload.end());

  static std::atomic<unsigned> counter{0};
  const std::string final_path = path_for(key);
  const std::string tmp = final_path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++) +
                          "." + std::to_string(std::random_device{}());
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return false;
    f.write(reinterpret_cast<const char*>(out.data()), static_cast<std::streamsize>(out.size()));
    if (!f) {
      fs::remove(tmp, ec);
      return false;
    }
  }
  fs::rename(tmp, final_path, ec);  // atomic on POSIX: readers see the old file or the new one
  if (ec) fs::remove(tmp, ec);
  return !ec;
}

}  // namespace umwelt::detail
