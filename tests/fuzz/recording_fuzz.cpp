// Fuzzes the recording index parsers (poses.csv, TUM, frames.csv, images.csv) and the
// simulator's JSON configs: whatever the bytes, each returns or throws
// umwelt::Error(invalid_argument), and never reads out of bounds.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "umwelt/error.hpp"
#include "umwelt/io/recording.hpp"
#include "umwelt/sim/config.hpp"

namespace {
template <class F>
void expect_clean(F f) {
  try {
    f();
  } catch (const umwelt::Error& e) {
    if (e.code() != umwelt::ErrorCode::invalid_argument) std::abort();
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  using namespace umwelt;
  expect_clean([&] {
    for (const auto& p : io::parse_poses_csv(text, "fuzz.csv"))
      if (!std::isfinite(p.t) || !std::isfinite(p.qw)) std::abort();
  });
  expect_clean([&] { io::parse_tum(text, "fuzz.tum"); });
  expect_clean([&] { io::parse_frames_csv(text, "frames.csv"); });
  expect_clean([&] { io::parse_images_csv(text, "images.csv"); });
  expect_clean([&] {
    const sim::AerialConfig c = sim::parse_aerial_config(text, "fuzz.json");
    if (!(c.range_min < c.range_max) || c.pulse.max_returns < 1 || c.pulse.max_returns > 8) std::abort();
  });
  expect_clean([&] { sim::parse_lz_config(text, "fuzz.json"); });
  expect_clean([&] { sim::parse_trail_config(text, "fuzz.json"); });
  expect_clean([&] { sim::parse_scout_config(text, "fuzz.json"); });
  return 0;
}
