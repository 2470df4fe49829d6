// `umwelt info FILE`: what a point-cloud file holds (points, fields, bounds,
// label histogram, warnings). A bad file exits non-zero with the reader's error.
#include <algorithm>
#include <cstdio>
#include <map>

#include "commands/commands.hpp"
#include "point_cloud.hpp"
#include "umwelt/error.hpp"

namespace umwelt::cli {

int info(const std::vector<std::string>& args) {
  if (args.size() != 1 || args[0].empty() || args[0][0] == '-') {
    std::fputs("usage: umwelt info FILE.{ply,pcd,las}\n", stderr);
    return 2;
  }
  const io::PointCloud c = io::read_point_cloud(args[0]);
  std::printf("%s: %zu points", args[0].c_str(), c.size());
  if (c.dropped_nonfinite) std::printf(" (%zu with NaN/Inf coordinates dropped)", c.dropped_nonfinite);
  std::printf("\nfields: x y z (%s)", c.coord_type == io::CoordType::f32 ? "f32" : "f64");
  const std::pair<const char*, bool> optional[] = {
      {"intensity", !c.intensity.empty()}, {"label", !c.label.empty()}, {"origin", c.has_origin()},
      {"range", !c.range.empty()}, {"return_number", !c.return_number.empty()},
      {"num_returns", !c.num_returns.empty()}, {"timestamp", !c.timestamp.empty()}, {"rgb", !c.rgb.empty()}};
  for (const auto& [name, has] : optional)
    if (has) std::printf(" %s", name);
  std::printf("\n");
  if (c.size()) {
    const std::vector<double>* cols[3] = {&c.x, &c.y, &c.z};
    std::printf("bounds:");
    for (int k = 0; k < 3; ++k) {
      const auto [lo, hi] = std::minmax_element(cols[k]->begin(), cols[k]->end());
      std::printf(" %c [%.6g, %.6g]", "xyz"[k], *lo, *hi);
    }
    std::printf("\n");
  }
  if (!c.timestamp.empty()) {
    const auto [lo, hi] = std::minmax_element(c.timestamp.begin(), c.timestamp.end());
    std::printf("time: [%.17g, %.17g] (%.6g s)\n", *lo, *hi, *hi - *lo);
  }
  if (!c.label.empty()) {
    std::map<std::uint32_t, std::size_t> h;
    for (auto l : c.label) ++h[l];
    std::printf("labels:");
    for (const auto& [l, n] : h) std::printf(" %u:%zu", l, n);
    std::printf("\n");
  }
  for (const auto& w : c.warnings) std::printf("warning: %s\n", w.c_str());
  return 0;
}

}  // namespace umwelt::cli
