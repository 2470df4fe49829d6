#pragma once
// A recording frame as the map pipelines take it: points and ray origins as x, y, z
// triples of double world metres (umwelt map, umwelt map lz).
#include <string>
#include <vector>

#include "umwelt/error.hpp"
#include "umwelt/io/point_cloud.hpp"

namespace umwelt::cli {

struct FrameRays {
  std::vector<double> points, origins;
};

// `what` names the frame in the error for a frame with points but no origins.
inline FrameRays frame_rays(const io::PointCloud& cloud, const std::string& what) {
  // An empty frame (or one whose every point was dropped) needs no origins.
  if (cloud.size() > 0 && !cloud.has_origin())
    throw Error(ErrorCode::invalid_argument, what + " has no ray origins (origin_x/y/z)");
  FrameRays r;
  r.points.resize(3 * cloud.size());
  r.origins.resize(3 * cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    r.points[3 * i] = cloud.x[i], r.points[3 * i + 1] = cloud.y[i], r.points[3 * i + 2] = cloud.z[i];
    r.origins[3 * i] = cloud.origin_x[i], r.origins[3 * i + 1] = cloud.origin_y[i], r.origins[3 * i + 2] = cloud.origin_z[i];
  }
  return r;
}

}  // namespace umwelt::cli
