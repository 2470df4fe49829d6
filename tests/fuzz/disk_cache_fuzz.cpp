// Fuzzes the on-disk cache reader: whatever bytes sit in a cache file, read()
// returns either nothing or exactly a payload that was written with that key,
// and never reads out of bounds.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "cache.hpp"

namespace {
const std::string& dir() {
  static const std::string d = (std::filesystem::temp_directory_path() / ("umwelt-fuzz-" + std::to_string(::getpid()))).string();
  return d;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  umwelt::detail::DiskCache cache(dir(), "fuzz");
  const std::string key = "fuzz|key";
  std::filesystem::create_directories(cache.dir());
  {
    std::ofstream f(cache.path_for(key), std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  auto got = cache.read(key);
  if (got && got->size() > size) std::abort();  // a payload cannot be larger than the file
  // Round trip: what we write with the fuzz bytes as payload reads back identically.
  std::vector<unsigned char> payload(data, data + size);
  if (cache.write(key, payload)) {
    auto back = cache.read(key);
    if (!back || *back != payload) std::abort();
  }
  return 0;
}
