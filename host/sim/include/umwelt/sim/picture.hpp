#pragma once
// PNG pictures of simulated scenes coloured by label (OpenCV core/imgproc/imgcodecs).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "umwelt/export.hpp"
#include "umwelt/io/point_cloud.hpp"

namespace umwelt::sim {

// Top-down: each pixel of `pixel_m` metres takes the label colour of its highest
// point, shaded by height; the side is capped at max_side pixels (pixels grow).
UMWELT_API void write_top_down_png(const std::string& path, const std::vector<io::PointCloud>& clouds,
                                   double pixel_m = 0.25, int max_side = 2400);

// Landing-zone patches side by side, top-down, each framed green (safe) or red (unsafe).
UMWELT_API void write_lz_mosaic_png(const std::string& path, const std::vector<io::PointCloud>& patches,
                                    const std::vector<bool>& safe, double patch_size, int tile_px = 160);

// An 8-bit BGR image (height x width x 3) or label image (height x width) as PNG.
UMWELT_API void write_png(const std::string& path, const std::vector<std::uint8_t>& pixels, int width, int height,
                          int channels);

// A camera image and its labels coloured by `palette` (BGR per label id), side by side.
UMWELT_API void write_image_and_labels_png(const std::string& path, const std::vector<std::uint8_t>& bgr,
                                           const std::vector<std::uint8_t>& labels, int width, int height,
                                           const std::vector<std::array<std::uint8_t, 3>>& palette);

}  // namespace umwelt::sim
