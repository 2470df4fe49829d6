// The ROC picture of `umwelt lz evaluate` (OpenCV drawing).
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "umwelt/error.hpp"
#include "umwelt/file.hpp"
#include "umwelt/lz_baselines/evaluation.hpp"

namespace umwelt::lz_baselines {
namespace {

constexpr int kWidth = 640, kHeight = 640;
constexpr int kLeft = 80, kTop = 30, kSide = 520;  // the plot square, in pixels

cv::Point to_pixel(double fpr, double tpr) {
  return {kLeft + int(std::lround(fpr * kSide)), kTop + kSide - int(std::lround(tpr * kSide))};
}

// Distinct colours (BGR), the first ones for the thesis's methods in its order.
const cv::Scalar kColours[] = {{40, 40, 200},  {40, 150, 40}, {200, 100, 20}, {0, 140, 230},
                               {160, 40, 160}, {20, 20, 20},  {150, 150, 0},  {90, 90, 160}};

}  // namespace

void draw_roc_png(const std::string& path, const std::vector<Scores>& methods) {
  cv::Mat img(kHeight, kWidth, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar ink(0, 0, 0), grid(225, 225, 225);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  // Grid, ticks and their labels every 0.1 (labelled every 0.2).
  for (int k = 0; k <= 10; ++k) {
    const double t = k / 10.0;
    cv::line(img, to_pixel(t, 0), to_pixel(t, 1), grid, 1);
    cv::line(img, to_pixel(0, t), to_pixel(1, t), grid, 1);
    cv::line(img, to_pixel(t, 0), to_pixel(t, 0) + cv::Point(0, 6), ink, 1);
    cv::line(img, to_pixel(0, t), to_pixel(0, t) - cv::Point(6, 0), ink, 1);
    if (k % 2 == 0) {
      char label[8];
      std::snprintf(label, sizeof label, "%.1f", t);
      cv::putText(img, label, to_pixel(t, 0) + cv::Point(-12, 22), font, 0.45, ink, 1, cv::LINE_AA);
      cv::putText(img, label, to_pixel(0, t) + cv::Point(-40, 5), font, 0.45, ink, 1, cv::LINE_AA);
    }
  }
  cv::rectangle(img, to_pixel(0, 1), to_pixel(1, 0), ink, 1);
  cv::putText(img, "false positive rate (unsafe patches called safe)", cv::Point(kLeft + 60, kTop + kSide + 50), font,
              0.5, ink, 1, cv::LINE_AA);
  cv::Mat ylabel(30, kSide, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(ylabel, "true positive rate (safe patches called safe)", cv::Point(70, 20), font, 0.5, ink, 1, cv::LINE_AA);
  cv::rotate(ylabel, ylabel, cv::ROTATE_90_COUNTERCLOCKWISE);
  ylabel.copyTo(img(cv::Rect(4, kTop, 30, kSide)));
  // The chance diagonal, dashed.
  for (int k = 0; k < 40; k += 2)
    cv::line(img, to_pixel(k / 40.0, k / 40.0), to_pixel((k + 1) / 40.0, (k + 1) / 40.0), cv::Scalar(130, 130, 130), 1,
             cv::LINE_AA);
  // One curve per method, and the legend (bottom right) with each AUC.
  const int legend_h = 22 * int(methods.size()) + 10;
  const cv::Point legend_at = to_pixel(1, 0) + cv::Point(-250, -legend_h - 8);
  cv::rectangle(img, legend_at, legend_at + cv::Point(242, legend_h), cv::Scalar(255, 255, 255), cv::FILLED);
  cv::rectangle(img, legend_at, legend_at + cv::Point(242, legend_h), ink, 1);
  for (std::size_t m = 0; m < methods.size(); ++m) {
    const cv::Scalar colour = kColours[m % (sizeof kColours / sizeof kColours[0])];
    const std::vector<RocPoint> curve = roc(methods[m].scores, methods[m].labels);
    std::vector<cv::Point> line;
    for (const RocPoint& p : curve) line.push_back(to_pixel(p.fpr, p.tpr));
    // Earlier curves thicker, so that a later one on top of it leaves it visible.
    cv::polylines(img, line, false, colour, 2 + 2 * int(methods.size() - 1 - m) / int(methods.size()), cv::LINE_AA);
    const cv::Point at = legend_at + cv::Point(10, 20 + 22 * int(m));
    cv::line(img, at + cv::Point(0, -5), at + cv::Point(30, -5), colour, 3, cv::LINE_AA);
    char label[128];
    std::snprintf(label, sizeof label, "%s  AUC %.3f", methods[m].method.substr(0, 16).c_str(),
                  auc(methods[m].scores, methods[m].labels));
    cv::putText(img, label, at + cv::Point(40, 0), font, 0.5, ink, 1, cv::LINE_AA);
  }
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw Error(ErrorCode::io, path + ": OpenCV could not encode the PNG");
  write_file(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace umwelt::lz_baselines
