#pragma once
// How close a ray comes to a tie, for the tests that compare ray casting with
// OctoMap: a double-precision Amanatides-Woo walk over grid coordinates (voxel
// units) that records, at every step, how far the line is from the voxel edge
// or corner where the two earliest boundary crossings would coincide, and how
// close each endpoint is to a voxel boundary. A ray whose gap is below ~1e-4
// voxel passes (nearly) exactly through an edge or corner: float arithmetic
// (OctoMap's) and exact arithmetic (ours) may choose differently there.
#include <algorithm>
#include <cmath>

namespace umwelt::test::reference {

inline double ray_tie_gap(const double a[3], const double b[3]) {
  double gap = 1e300;
  int c[3], end[3], step[3];
  double tmax[3], d[3];
  for (int i = 0; i < 3; ++i) {
    d[i] = b[i] - a[i];
    c[i] = static_cast<int>(std::floor(a[i]));
    end[i] = static_cast<int>(std::floor(b[i]));
    step[i] = d[i] > 0 ? 1 : (d[i] < 0 ? -1 : 0);
    tmax[i] = step[i] ? ((step[i] > 0 ? c[i] + 1 : c[i]) - a[i]) / d[i] : 1e300;
    gap = std::min({gap, std::fabs(a[i] - std::round(a[i])), std::fabs(b[i] - std::round(b[i]))});
  }
  for (int guard = 0; guard < 1 << 20; ++guard) {
    int best = -1;
    for (int i = 2; i >= 0; --i)
      if (c[i] != end[i] && (best < 0 || tmax[i] < tmax[best])) best = i;
    if (best < 0) break;
    // At the earlier crossing, the other axis is |dt| * |d| from its boundary.
    for (int i = 0; i < 3; ++i)
      if (i != best && c[i] != end[i])
        gap = std::min(gap, std::fabs(tmax[i] - tmax[best]) * std::min(std::fabs(d[i]), std::fabs(d[best])));
    c[best] += step[best];
    tmax[best] += 1.0 / std::fabs(d[best]);
  }
  return gap;
}

}  // namespace umwelt::test::reference
