// Label pictures through OpenCV.
#include "umwelt/sim/picture.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "umwelt/error.hpp"
#include "umwelt/file.hpp"
#include "umwelt/sim/labels.hpp"

namespace umwelt::sim {

namespace {
// Paints the highest point per pixel of `c` into `img` (and its height into `top`).
void paint(cv::Mat& img, cv::Mat& top, const io::PointCloud& c, double x0, double y1, double pixel, int ox, int oy,
           double z0, double z1) {
  for (std::size_t i = 0; i < c.size(); ++i) {
    const int u = ox + int((c.x[i] - x0) / pixel), v = oy + int((y1 - c.y[i]) / pixel);
    if (u < 0 || v < 0 || u >= img.cols || v >= img.rows) continue;
    float& t = top.at<float>(v, u);
    if (float(c.z[i]) <= t) continue;
    t = float(c.z[i]);
    const auto l = c.label.empty() || c.label[i] >= label_count ? 0u : c.label[i];
    const double shade = 0.55 + 0.45 * std::clamp((c.z[i] - z0) / std::max(1e-9, z1 - z0), 0.0, 1.0);
    const auto& col = kLabelColours[l];
    img.at<cv::Vec3b>(v, u) = cv::Vec3b(cv::saturate_cast<uchar>(col[0] * shade), cv::saturate_cast<uchar>(col[1] * shade),
                                        cv::saturate_cast<uchar>(col[2] * shade));
  }
}

// Encoded in memory, then written all or nothing (umwelt/file.hpp): cv::imwrite
// reports no failed write.
void save(const std::string& path, const cv::Mat& img) {
  std::vector<uchar> png;
  bool ok = false;
  try {
    const std::string ext = std::filesystem::path(path).extension().string();  // the format, as imwrite chose it
    ok = cv::imencode(ext.empty() ? ".png" : ext, img, png);
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::io, path + ": cannot encode the picture: " + e.what());
  }
  if (!ok) throw Error(ErrorCode::io, path + ": cannot encode the picture");
  write_file(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}
}  // namespace

void write_top_down_png(const std::string& path, const std::vector<io::PointCloud>& clouds, double pixel, int max_side) {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0, z0 = x0, z1 = -x0;
  for (const auto& c : clouds)
    for (std::size_t i = 0; i < c.size(); ++i) {
      x0 = std::min(x0, c.x[i]), x1 = std::max(x1, c.x[i]);
      y0 = std::min(y0, c.y[i]), y1 = std::max(y1, c.y[i]);
      z0 = std::min(z0, c.z[i]), z1 = std::max(z1, c.z[i]);
    }
  if (!(x1 >= x0)) x0 = x1 = y0 = y1 = z0 = z1 = 0;
  pixel = std::max(pixel, std::max(x1 - x0, y1 - y0) / max_side);
  const int w = int((x1 - x0) / pixel) + 1, h = int((y1 - y0) / pixel) + 1;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(0, 0, 0)), top(h, w, CV_32F, cv::Scalar(-1e30f));
  for (const auto& c : clouds) paint(img, top, c, x0, y1, pixel, 0, 0, z0, z1);
  save(path, img);
}

void write_lz_mosaic_png(const std::string& path, const std::vector<io::PointCloud>& patches,
                         const std::vector<bool>& safe, double patch_size, int tile_px) {
  const int n = std::max<int>(1, int(patches.size()));
  const int cols = std::min(n, 8), rows = (n + cols - 1) / cols, border = 6, cell = tile_px + 2 * border;
  cv::Mat img(rows * cell, cols * cell, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat top(img.rows, img.cols, CV_32F, cv::Scalar(-1e30f));
  const double pixel = patch_size / tile_px;
  for (std::size_t k = 0; k < patches.size(); ++k) {
    const int ox = int(k % std::size_t(cols)) * cell, oy = int(k / std::size_t(cols)) * cell;
    const cv::Scalar frame = k < safe.size() && safe[k] ? cv::Scalar(0, 200, 0) : cv::Scalar(0, 0, 230);
    cv::rectangle(img, cv::Rect(ox, oy, cell, cell), frame, border);
    cv::Mat tile = img(cv::Rect(ox + border, oy + border, tile_px, tile_px));
    cv::Mat tile_top = top(cv::Rect(ox + border, oy + border, tile_px, tile_px));
    paint(tile, tile_top, patches[k], -patch_size / 2, patch_size / 2, pixel, 0, 0, -0.05, 0.4);
  }
  save(path, img);
}

void write_png(const std::string& path, const std::vector<std::uint8_t>& pixels, int width, int height, int channels) {
  if (pixels.size() != std::size_t(width) * std::size_t(height) * std::size_t(channels))
    throw Error(ErrorCode::invalid_argument, path + ": pixel buffer does not match the image size");
  const cv::Mat img(height, width, channels == 3 ? CV_8UC3 : CV_8UC1, const_cast<std::uint8_t*>(pixels.data()));
  save(path, img);
}

void write_image_and_labels_png(const std::string& path, const std::vector<std::uint8_t>& bgr,
                                const std::vector<std::uint8_t>& labels, int width, int height,
                                const std::vector<std::array<std::uint8_t, 3>>& palette) {
  cv::Mat img(height, 2 * width, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat(height, width, CV_8UC3, const_cast<std::uint8_t*>(bgr.data())).copyTo(img(cv::Rect(0, 0, width, height)));
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const std::uint8_t l = labels[std::size_t(v) * std::size_t(width) + std::size_t(u)];
      const auto c = l < palette.size() ? palette[l] : std::array<std::uint8_t, 3>{255, 255, 255};
      img.at<cv::Vec3b>(v, width + u) = cv::Vec3b(c[0], c[1], c[2]);
    }
  save(path, img);
}

}  // namespace umwelt::sim
