#include "tracking/background.h"

#include <gtest/gtest.h>

namespace splash::tracking {
namespace {

// The band-pass background is the mean over the (2 h + 1)^2 box, the frame's edges reflected
// (OpenCV's BORDER_REFLECT: ... c b a | a b c ...).
TEST(BackgroundTest, BandpassIsTheLocalBoxMean) {
  cv::Mat f(20, 30, CV_32F);
  cv::RNG(1).fill(f, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::Mat bg;
  BandpassBackground(f, 3, &bg);
  auto reflect = [](int i, int n) { return i < 0 ? -i - 1 : (i >= n ? 2 * n - i - 1 : i); };
  for (auto [r, c] : {std::pair{10, 15}, std::pair{0, 0}, std::pair{19, 29}, std::pair{2, 27}}) {
    double sum = 0;
    for (int dr = -3; dr <= 3; ++dr) {
      for (int dc = -3; dc <= 3; ++dc) sum += f.at<float>(reflect(r + dr, 20), reflect(c + dc, 30));
    }
    EXPECT_NEAR(bg.at<float>(r, c), sum / 49, 1e-5) << r << "," << c;
  }
}

TEST(BackgroundTest, NoneIsTheFramesMedianLevel) {
  cv::Mat f(16, 16, CV_32F, cv::Scalar(0.3));
  f.at<float>(4, 4) = 1;  // a particle does not move the median
  cv::Mat bg;
  UniformBackground(f, &bg);
  EXPECT_EQ(bg.size(), f.size());
  EXPECT_FLOAT_EQ(bg.at<float>(0, 0), 0.3f);
  EXPECT_FLOAT_EQ(bg.at<float>(15, 15), 0.3f);
}

TEST(BackgroundTest, ModeNames) {
  for (BackgroundMode m : {BackgroundMode::kAuto, BackgroundMode::kMedian,
                           BackgroundMode::kBandpass, BackgroundMode::kNone}) {
    auto back = ParseBackgroundMode(BackgroundModeName(m), "background.mode");
    ASSERT_TRUE(back);
    EXPECT_EQ(*back, m);
  }
  auto bad = ParseBackgroundMode("mean", "background.mode");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("background.mode"), std::string::npos);
}

}  // namespace
}  // namespace splash::tracking
