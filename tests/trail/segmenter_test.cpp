// The segmentation network's input convention from ONNX metadata
// (trail::segmenter_input_from_metadata): what tools/trail_train.py writes maps
// to the image_input options it describes, absent keys keep the defaults, and a
// malformed value is an error naming the key (a model exported with its box in
// pixels, an unknown channel order, a zero std, junk after a number).
#include <gtest/gtest.h>

#include <string>

#include "umwelt/error.hpp"
#include "umwelt/trail/segmenter.hpp"

namespace umwelt::test {
namespace {

using Metadata = std::map<std::string, std::string>;

TEST(SegmenterInput, TheTrainingsConventionMapsToTheImageInput) {
  const trail::SegmenterInput in = trail::segmenter_input_from_metadata(
      {{"input_order", "rgb"}, {"input_mean", "123.675,116.28,103.53"}, {"input_std", "58.395,57.12,57.375"},
       {"input_resize", "linear"}, {"output_box", "0.25,0,0.75,0.5"}, {"labels", "a,b"}});
  EXPECT_EQ(in.image.source_channel, (std::array<std::uint32_t, 3>{2, 1, 0}));  // BGR frames to an RGB network
  EXPECT_FLOAT_EQ(in.image.mean[0], 123.675f);
  EXPECT_FLOAT_EQ(in.image.mean[2], 103.53f);
  EXPECT_FLOAT_EQ(in.image.scale[1], 1.f / 57.12f);
  EXPECT_EQ(in.image.resize, ops::ImageResize::linear);
  EXPECT_EQ(in.output_box, (std::array<double, 4>{0.25, 0, 0.75, 0.5}));
  const trail::SegmenterInput bgr = trail::segmenter_input_from_metadata({{"input_order", "bgr"},
                                                                          {"input_resize", "nearest"}});
  EXPECT_EQ(bgr.image.source_channel, (std::array<std::uint32_t, 3>{0, 1, 2}));
  EXPECT_EQ(bgr.image.resize, ops::ImageResize::nearest);
  const trail::SegmenterInput none = trail::segmenter_input_from_metadata({});
  EXPECT_EQ(none.output_box, (std::array<double, 4>{0, 0, 1, 1}));
  EXPECT_FLOAT_EQ(none.image.scale[0], 1.f / 255.f);
}

void expect_refused(const Metadata& md, const std::string& names) {
  try {
    trail::segmenter_input_from_metadata(md);
    ADD_FAILURE() << "accepted " << md.begin()->first << " = " << md.begin()->second;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(names), std::string::npos) << e.what();
  }
}

TEST(SegmenterInput, MalformedValuesAreRefusedByName) {
  expect_refused({{"output_box", "0,0,640,480"}}, "`output_box` must be fractions");
  expect_refused({{"output_box", "0.5,0,0.25,1"}}, "`output_box` must be fractions");
  expect_refused({{"output_box", "0,0,1"}}, "`output_box` needs 4");
  expect_refused({{"input_order", "rbg"}}, "`input_order` must be rgb or bgr");
  expect_refused({{"input_std", "58,0,57"}}, "`input_std` must be positive");
  expect_refused({{"input_mean", "1,2,3x"}}, "`input_mean`: `3x` is not a finite number");
  expect_refused({{"input_mean", "1,nan,3"}}, "`input_mean`: `nan` is not a finite number");
  expect_refused({{"input_resize", "cubic"}}, "`input_resize` must be linear or nearest");
}

}  // namespace
}  // namespace umwelt::test
