#pragma once
// On-disk cache of built kernels (OpenCL binaries, Vulkan pipeline caches).
// An entry stores its full key and a checksum of its payload; anything that does
// not match on read is treated as absent, so a corrupt or stale file is rebuilt,
// never trusted. Writes go to a temporary file renamed into place, so parallel
// processes never see a half-written entry.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace umwelt::detail {

std::uint64_t fnv1a64(const void* data, std::size_t bytes, std::uint64_t seed = 14695981039346656037ull);
std::string hex64(std::uint64_t v);

class DiskCache {
 public:
  // `dir` empty: UMWELT_CACHE_DIR, else $XDG_CACHE_HOME/umwelt, else $HOME/.cache/umwelt.
  DiskCache(const std::string& dir, const std::string& kind);
  // File that holds `key`.
  std::string path_for(const std::string& key) const;
  std::optional<std::vector<unsigned char>> read(const std::string& key) const;
  // False (and nothing written) when the directory cannot be used; never throws.
  bool write(const std::string& key, const std::vector<unsigned char>& payload) const;
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
};

}  // namespace umwelt::detail
