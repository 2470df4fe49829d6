#pragma once
// PNG pictures of simulated scenes coloured by label (OpenCV core/imgproc/imgcodecs).
#include <string>
#include <vector>

#include "point_cloud.hpp"

namespace umwelt::sim {

// Top-down: each pixel of `pixel_m` metres takes the label colour of its highest
// point, shaded by height; the side is capped at max_side pixels (pixels grow).
void write_top_down_png(const std::string& path, const std::vector<io::PointCloud>& clouds, double pixel_m = 0.25,
                        int max_side = 2400);

// Landing-zone patches side by side, top-down, each framed green (safe) or red (unsafe).
void write_lz_mosaic_png(const std::string& path, const std::vector<io::PointCloud>& patches,
                         const std::vector<bool>& safe, double patch_size, int tile_px = 160);

}  // namespace umwelt::sim
