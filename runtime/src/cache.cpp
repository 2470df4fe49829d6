#include "cache.hpp"

#include <fcntl.h>
#include <sodium.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>

namespace umwelt::detail {
namespace fs = std::filesystem;
namespace {
constexpr char kMagic[8] = {'U', 'M', 'W', 'C', 'A', 'C', 'H', '2'};
constexpr std::size_t kMac = 32;     // HMAC-SHA256
constexpr std::size_t kSecret = 32;  // bytes of the per-directory key
// magic, key length, key, payload length, payload, MAC
constexpr std::size_t kFixed = sizeof kMagic + 8 + 8 + kMac;

std::string default_root() {
  if (const char* d = std::getenv("UMWELT_CACHE_DIR"); d && *d) return d;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/umwelt";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/umwelt";
  // No home: a directory of this user's own, never one shared by every user.
  std::error_code ec;
  fs::path tmp = fs::temp_directory_path(ec);
  if (ec) tmp = "/tmp";
  return (tmp / ("umwelt-cache-" + std::to_string(::geteuid()))).string();
}

void put_u64(std::vector<unsigned char>& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<unsigned char>(v >> (8 * i)));
}
std::uint64_t get_u64(const unsigned char* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= std::uint64_t(p[i]) << (8 * i);
  return v;
}

// Why `path` may not hold cache files (empty when it may): a directory of this
// user's, not writable by group or others.
std::string untrusted_dir(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "`" + path + "`: " + std::strerror(errno);
  if (!S_ISDIR(st.st_mode)) return "`" + path + "` is not a directory";
  if (st.st_uid != ::geteuid())
    return "`" + path + "` belongs to uid " + std::to_string(st.st_uid) + ", not to this user (" +
           std::to_string(::geteuid()) + ")";
  if (st.st_mode & (S_IWGRP | S_IWOTH)) return "`" + path + "` is writable by other users";
  return {};
}

// Opens a file for reading only if it is a regular file of this user's that
// others cannot write: never follows a link, never blocks on a FIFO. -1 otherwise.
int open_owned(const std::string& path, std::uint64_t& size) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return -1;
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || st.st_uid != ::geteuid() ||
      (st.st_mode & (S_IWGRP | S_IWOTH))) {
    ::close(fd);
    return -1;
  }
  size = static_cast<std::uint64_t>(st.st_size);
  return fd;
}

bool read_exact(int fd, unsigned char* out, std::size_t n) {
  while (n > 0) {
    const ssize_t r = ::read(fd, out, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    out += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

bool write_exact(int fd, const unsigned char* in, std::size_t n) {
  while (n > 0) {
    const ssize_t r = ::write(fd, in, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    in += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

std::string temp_name(const std::string& final_path) {
  static std::atomic<unsigned> counter{0};
  return final_path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++) + "." +
         std::to_string(std::random_device{}());
}

// Writes `bytes` to a new file (mode 0600) and renames it to `path`; every
// write and the close are checked, and nothing is left behind on failure.
bool write_file_atomically(const std::string& path, const std::vector<unsigned char>& bytes, bool replace) {
  const std::string tmp = temp_name(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
  if (fd < 0) return false;
  const bool written = write_exact(fd, bytes.data(), bytes.size());
  const bool closed = ::close(fd) == 0;
  // rename replaces an existing entry atomically; link refuses to (for the secret,
  // which two processes may create at once: the first one wins, both use it).
  const bool placed = written && closed && (replace ? ::rename(tmp.c_str(), path.c_str()) == 0
                                                    : ::link(tmp.c_str(), path.c_str()) == 0);
  if (!placed || !replace) ::unlink(tmp.c_str());
  return placed;
}

// libsodium rather than OpenSSL: OpenSSL cleans itself up in an atexit handler,
// which runs before the static objects that save their caches when they are
// destroyed (a Vulkan context's pipeline cache), and HMAC then crashes.
std::vector<unsigned char> mac(const std::vector<unsigned char>& secret, const unsigned char* data, std::size_t n) {
  static_assert(crypto_auth_hmacsha256_BYTES == kMac && crypto_auth_hmacsha256_KEYBYTES == kSecret);
  if (sodium_init() < 0 || secret.size() != kSecret) return {};
  std::vector<unsigned char> out(kMac);
  crypto_auth_hmacsha256(out.data(), data, n, secret.data());
  return out;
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

bool DiskCache::trusted_dir() const {
  // Directories this cache creates are private (0700); existing ones are checked as they are.
  const fs::path root = fs::path(dir_).parent_path();
  std::error_code ec;
  fs::create_directories(root.parent_path(), ec);
  ::mkdir(root.c_str(), 0700);
  ::mkdir(dir_.c_str(), 0700);
  disabled_ = untrusted_dir(root.string());
  if (disabled_.empty()) disabled_ = untrusted_dir(dir_);
  return disabled_.empty();
}

std::optional<std::vector<unsigned char>> DiskCache::secret(bool create) const {
  // One key per cache root, beside the kind folders (opencl/, vulkan/).
  const std::string path = (fs::path(dir_).parent_path() / "secret").string();
  for (int attempt = 0; attempt < 2; ++attempt) {
    std::uint64_t size = 0;
    if (const int fd = open_owned(path, size); fd >= 0) {
      std::vector<unsigned char> s(kSecret);
      struct stat st {};
      const bool ok = size == kSecret && ::fstat(fd, &st) == 0 && (st.st_mode & 077) == 0 &&
                      read_exact(fd, s.data(), s.size());
      ::close(fd);
      if (ok) return s;
      disabled_ = "`" + path + "` is not a private 32-byte key of this user's";
      return std::nullopt;
    }
    if (!create || errno != ENOENT) return std::nullopt;
    if (sodium_init() < 0) return std::nullopt;
    std::vector<unsigned char> fresh(kSecret);
    randombytes_buf(fresh.data(), fresh.size());
    write_file_atomically(path, fresh, false);  // lost a race: the next round reads the winner's
  }
  return std::nullopt;
}

std::optional<std::vector<unsigned char>> DiskCache::read(const std::string& key) const {
  if (!trusted_dir()) return std::nullopt;
  const auto sec = secret(false);
  if (!sec) return std::nullopt;  // no entry can carry a valid MAC yet
  std::uint64_t size = 0;
  const int fd = open_owned(path_for(key), size);
  if (fd < 0) return std::nullopt;
  std::optional<std::vector<unsigned char>> result;
  // The header first: nothing beyond what it states (and the hard cap) is read.
  std::vector<unsigned char> all(sizeof kMagic + 8);
  const std::uint64_t want_min = kFixed + key.size();
  if (size >= want_min && size <= kMaxEntryBytes && read_exact(fd, all.data(), all.size()) &&
      std::memcmp(all.data(), kMagic, sizeof kMagic) == 0 && get_u64(all.data() + sizeof kMagic) == key.size()) {
    all.resize(static_cast<std::size_t>(size));
    if (read_exact(fd, all.data() + sizeof kMagic + 8, all.size() - sizeof kMagic - 8)) {
      const std::size_t key_at = sizeof kMagic + 8, len_at = key_at + key.size(), payload_at = len_at + 8;
      const std::uint64_t payload_len = get_u64(all.data() + len_at);
      const auto expect = mac(*sec, all.data(), all.size() - kMac);
      if (payload_len == size - want_min && std::memcmp(all.data() + key_at, key.data(), key.size()) == 0 &&
          expect.size() == kMac && sodium_memcmp(expect.data(), all.data() + all.size() - kMac, kMac) == 0)
        result.emplace(all.begin() + static_cast<std::ptrdiff_t>(payload_at),
                       all.end() - static_cast<std::ptrdiff_t>(kMac));
    }
  }
  ::close(fd);
  return result;
}

bool DiskCache::write(const std::string& key, const std::vector<unsigned char>& payload) const {
  if (kFixed + key.size() + payload.size() > kMaxEntryBytes || !trusted_dir()) return false;
  const auto sec = secret(true);
  if (!sec) return false;
  std::vector<unsigned char> out(kMagic, kMagic + sizeof kMagic);
  put_u64(out, key.size());
  out.insert(out.end(), key.begin(), key.end());
  put_u64(out, payload.size());
  out.insert(out.end(), payload.begin(), payload.end());
  const auto m = mac(*sec, out.data(), out.size());
  if (m.size() != kMac) return false;
  out.insert(out.end(), m.begin(), m.end());
  // atomic on POSIX: readers see the old entry or the new one
  return write_file_atomically(path_for(key), out, true);
}

}  // namespace umwelt::detail
