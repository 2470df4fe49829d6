#pragma once
// On-disk cache of built kernels (OpenCL binaries, Vulkan pipeline caches).
//
// Bytes read back are handed to a driver (PoCL's binaries are native code), so
// an entry is used only if this library wrote it in exactly this form:
// - every entry ends with an HMAC-SHA256 of everything before it, keyed by a
//   per-user secret (<dir>/secret: 32 random bytes, mode 0600) that only the
//   owner can read; a truncated, corrupt, stale or planted entry is treated as absent;
// - the directory and its parent must be owned by the current user and not
//   writable by group or others, else the cache is disabled (disabled_reason())
//   and kernels are built from source; the default directory is per user and
//   created 0700;
// - entries are opened without following links, must be regular files owned by
//   the current user and not writable by others, and are read up to the size
//   their header states (at most kMaxEntryBytes): a FIFO, a device, a symlink
//   or a directory in the cache is absent, never a hang or an exception.
// Writes go to a temporary file (every write and the close checked) renamed
// into place, so parallel processes never see a half-written entry.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace umwelt::detail {

std::uint64_t fnv1a64(const void* data, std::size_t bytes, std::uint64_t seed = 14695981039346656037ull);
std::string hex64(std::uint64_t v);

class DiskCache {
 public:
  static constexpr std::uint64_t kMaxEntryBytes = std::uint64_t{256} << 20;

  // `dir` empty: UMWELT_CACHE_DIR, else $XDG_CACHE_HOME/umwelt, else $HOME/.cache/umwelt,
  // else <tmp>/umwelt-cache-<uid>. Entries live in <dir>/<kind>.
  DiskCache(const std::string& dir, const std::string& kind);
  // File that holds `key`.
  std::string path_for(const std::string& key) const;
  // The payload written with `key`, or nothing (absent, or not to be trusted); never throws.
  std::optional<std::vector<unsigned char>> read(const std::string& key) const;
  // False (and nothing written) when the directory cannot be used; never throws.
  bool write(const std::string& key, const std::vector<unsigned char>& payload) const;
  const std::string& dir() const { return dir_; }
  // Why the directory is not used (owned by another user, writable by others, ...);
  // empty while it is usable. Updated by read() and write().
  const std::string& disabled_reason() const { return disabled_; }

 private:
  bool trusted_dir() const;
  std::optional<std::vector<unsigned char>> secret(bool create) const;
  std::string dir_;
  mutable std::string disabled_;
};

}  // namespace umwelt::detail
