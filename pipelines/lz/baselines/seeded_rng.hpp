#pragma once
// OpenCV's k-means++ seeding and the forests' bootstrap samples draw from the
// thread's cv::theRNG(): this sets it to a fixed state for a scope (the same model
// from the same data, every run) and puts the caller's state back afterwards.
#include <cstdint>
#include <opencv2/core.hpp>

namespace umwelt::lz_baselines::detail {

class SeededOpenCvRng {
 public:
  explicit SeededOpenCvRng(std::uint64_t seed) : caller_(cv::theRNG()) { cv::theRNG().state = seed; }
  ~SeededOpenCvRng() { cv::theRNG() = caller_; }
  SeededOpenCvRng(const SeededOpenCvRng&) = delete;
  SeededOpenCvRng& operator=(const SeededOpenCvRng&) = delete;

 private:
  cv::RNG caller_;
};

}  // namespace umwelt::lz_baselines::detail
