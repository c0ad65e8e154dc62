#include "replanbench/common/image_evidence.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace replanbench {
namespace {

// a grey scene with a bright box (label `bits`) at (x, y), size w x h
void Box(Image* img, LabelMask* m, int x, int y, int w, int h, std::uint8_t level,
         std::uint8_t bits) {
  for (int yy = y; yy < y + h; ++yy) {
    for (int xx = x; xx < x + w; ++xx) {
      std::uint8_t* p = img->At(xx, yy);
      p[0] = p[1] = p[2] = level;
      if (m) m->bits[std::size_t(yy) * m->width + xx] |= bits;
    }
  }
}

Image Grey(int w, int h, std::uint8_t level) {
  Image img(w, h, 3);
  std::fill(img.pixels.begin(), img.pixels.end(), level);
  return img;
}

TEST(ImageEvidence, ShiftOfTheTargetAndTheGripperInPixels) {
  Image before = Grey(100, 80, 50), after = Grey(100, 80, 50);
  LabelMask mb(100, 80), ma(100, 80);
  Box(&before, &mb, 20, 30, 10, 10, 220, LabelMask::kTarget | LabelMask::kGripper);
  Box(&after, &ma, 26, 38, 10, 10, 220, LabelMask::kTarget | LabelMask::kGripper);
  const ImageEvidence e = MeasureImageEvidence(before, mb, after, ma);
  ASSERT_TRUE(e.measured);
  EXPECT_EQ(e.target_px_before, 100);
  EXPECT_EQ(e.target_px_after, 100);
  EXPECT_NEAR(e.target_shift_px, 10.0, 1e-9);  // (6, 8)
  EXPECT_NEAR(e.gripper_shift_px, 10.0, 1e-9);
  EXPECT_NEAR(e.motion, 0.1, 1e-9);
  // the box moved: most of the region of interest changed
  EXPECT_GT(e.roi_change, 0.2);
  EXPECT_NEAR(e.target_contrast, 170.0 / 255.0, 1e-9);
}

TEST(ImageEvidence, NoChangeMeansNoMotionAndNoChangedPixels) {
  Image img = Grey(60, 40, 90);
  LabelMask m(60, 40);
  Box(&img, &m, 10, 10, 8, 8, 200, LabelMask::kTarget);
  const ImageEvidence e = MeasureImageEvidence(img, m, img, m);
  EXPECT_TRUE(e.measured);
  EXPECT_DOUBLE_EQ(e.target_shift_px, 0.0);
  EXPECT_DOUBLE_EQ(e.gripper_shift_px, -1.0);  // no gripper label
  EXPECT_DOUBLE_EQ(e.motion, 0.0);
  EXPECT_DOUBLE_EQ(e.roi_change, 0.0);
}

TEST(ImageEvidence, LuminanceAndContrastFollowTheLighting) {
  // the same scene at full and at half light: half the luminance, half the contrast
  Image bright = Grey(40, 40, 100), dim = Grey(40, 40, 50);
  LabelMask m(40, 40);
  Box(&bright, &m, 15, 15, 6, 6, 240, LabelMask::kTarget);
  Box(&dim, nullptr, 15, 15, 6, 6, 120, 0);
  const ImageEvidence eb = MeasureImageEvidence(bright, m, bright, m);
  const ImageEvidence ed = MeasureImageEvidence(dim, m, dim, m);
  EXPECT_NEAR(ed.luminance_after / eb.luminance_after, 0.5, 1e-9);
  EXPECT_NEAR(ed.target_contrast / eb.target_contrast, 0.5, 1e-9);
}

TEST(ImageEvidence, AnOccludedTargetHasFewerPixelsAndNoShiftWhenHidden) {
  Image before = Grey(50, 50, 80), after = Grey(50, 50, 80);
  LabelMask mb(50, 50), ma(50, 50);
  Box(&before, &mb, 10, 10, 10, 10, 200, LabelMask::kTarget);
  const ImageEvidence e = MeasureImageEvidence(before, mb, after, ma);
  EXPECT_TRUE(e.measured);
  EXPECT_EQ(e.target_px_after, 0);
  EXPECT_DOUBLE_EQ(e.target_shift_px, -1.0);
  EXPECT_DOUBLE_EQ(e.target_contrast, 0.0);
  // it vanished: a visible change of its extent
  EXPECT_NEAR(e.motion, 10.0 / 50, 1e-12);
}

TEST(ImageEvidence, WithoutMasksOnlyLuminanceIsMeasured) {
  const Image img = Grey(10, 10, 255);
  const ImageEvidence e = MeasureImageEvidence(img, LabelMask{}, img, LabelMask(5, 5));
  EXPECT_FALSE(e.measured);
  EXPECT_NEAR(e.luminance_after, 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(e.motion, 0.0);
}

TEST(ImageEvidence, JsonNamesEveryField) {
  ImageEvidence e;
  e.lighting_scale = 0.5;
  const auto j = nlohmann::json::parse(EvidenceJson(e));
  EXPECT_EQ(j.size(), 17u);
  EXPECT_DOUBLE_EQ(j.at("lighting_scale").get<double>(), 0.5);
  EXPECT_FALSE(j.at("measured").get<bool>());
}

}  // namespace
}  // namespace replanbench
