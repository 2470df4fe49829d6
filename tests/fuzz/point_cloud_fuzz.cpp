// Fuzzes one point-cloud reader (chosen at build time: UMWELT_FUZZ_PLY, _PCD or
// _LAS): whatever the bytes, the reader returns a consistent cloud of finite
// points or throws umwelt::Error, and never reads out of bounds.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "umwelt/error.hpp"
#include "umwelt/io/point_cloud.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace umwelt::io;
  try {
#if defined(UMWELT_FUZZ_PLY)
    const PointCloud c = parse_ply(data, size, "fuzz.ply");
#elif defined(UMWELT_FUZZ_PCD)
    const PointCloud c = parse_pcd(data, size, "fuzz.pcd");
#else
    const PointCloud c = parse_las(data, size, "fuzz.las");
#endif
    c.check_columns("fuzz");  // throws (and so aborts below) if a column is short
    for (std::size_t i = 0; i < c.size(); ++i)
      if (!std::isfinite(c.x[i]) || !std::isfinite(c.y[i]) || !std::isfinite(c.z[i])) std::abort();
    if (c.dropped_nonfinite > 0 && c.warnings.empty()) std::abort();
  } catch (const umwelt::Error& e) {
    if (e.code() != umwelt::ErrorCode::invalid_argument) std::abort();
  }
#if defined(UMWELT_FUZZ_PCD)
  // The LZF decoder on its own, into a buffer of a size taken from the input.
  if (size > 2) {
    std::vector<unsigned char> out(std::size_t(data[0]) << 4 | data[1]);
    lzf_decompress(data + 2, size - 2, out.data(), out.size());
  }
#endif
  return 0;
}
