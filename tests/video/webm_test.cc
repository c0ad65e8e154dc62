// WebM writing and reading through FFmpeg's libraries: frame count, size, and that the pictures
// survive the encoding (a moving square is where it was drawn).
#include "replanbench/video/webm.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace replanbench::video {
namespace {

namespace fs = std::filesystem;

// A grey picture with a red square whose column encodes the frame.
Image Square(int index, int w = 160, int h = 120) {
  Image img(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.At(x, y);
      const bool in = x >= 8 + 10 * index && x < 28 + 10 * index && y >= 50 && y < 70;
      p[0] = in ? 220 : 128;
      p[1] = in ? 30 : 128;
      p[2] = in ? 30 : 128;
    }
  }
  return img;
}

fs::path TempFile(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("rb_video_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

// the column of the red square's centre in a decoded frame
double RedColumn(const Image& img) {
  double sum = 0, n = 0;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* p = img.At(x, y);
      if (p[0] > 180 && p[1] < 90) {
        sum += x;
        n += 1;
      }
    }
  }
  return n > 0 ? sum / n : -1;
}

TEST(WebmTest, WritesAndDecodesEveryFrame) {
  const fs::path file = TempFile("square.webm");
  {
    WebmWriter writer(file, 160, 120, 10);
    for (int i = 0; i < 12; ++i) writer.Add(Square(i));
    writer.Close();
    EXPECT_EQ(writer.frames(), 12);
  }
  const DecodedVideo v = ReadWebm(file, /*keep_frames=*/true);
  EXPECT_EQ(v.width, 160);
  EXPECT_EQ(v.height, 120);
  EXPECT_EQ(v.frames, 12);
  ASSERT_EQ(v.images.size(), 12u);
  EXPECT_NEAR(v.duration_s, 1.2, 0.11);
  // the square moved 10 px a frame; the lossy codec keeps it within a pixel or two
  EXPECT_NEAR(RedColumn(v.images.front()), 17.5, 2.0);
  EXPECT_NEAR(RedColumn(v.images.back()), 17.5 + 110, 2.0);
}

TEST(WebmTest, ScalesFramesOfAnotherSize) {
  const fs::path file = TempFile("scaled.webm");
  WebmWriter writer(file, 80, 60, 5);
  writer.Add(Square(0, 320, 240));
  writer.Add(Square(1, 320, 240));
  writer.Close();
  const DecodedVideo v = ReadWebm(file);
  EXPECT_EQ(v.width, 80);
  EXPECT_EQ(v.height, 60);
  EXPECT_EQ(v.frames, 2);
  EXPECT_TRUE(v.images.empty());
}

TEST(WebmTest, RefusesBadSizesAndFiles) {
  EXPECT_THROW(WebmWriter(TempFile("odd.webm"), 161, 120, 10), InputError);
  EXPECT_THROW(WebmWriter(TempFile("fps.webm"), 160, 120, 0), InputError);
  EXPECT_THROW(WebmWriter("/nonexistent/dir/x.webm", 160, 120, 10), InputError);
  EXPECT_THROW(ReadWebm(TempFile("missing.webm")), InputError);
}

TEST(MotionStripTest, TilesEvenlySpacedFrames) {
  std::vector<Image> frames;
  for (int i = 0; i < 11; ++i) frames.push_back(Square(i));
  const Image strip = MotionStrip(frames, 5, 80);
  EXPECT_EQ(strip.width, 5 * 80 + 4 * 2);
  EXPECT_EQ(strip.height, 60);
  EXPECT_TRUE(MotionStrip({}, 5, 80).empty());
  // the first tile is frame 0 and the last tile frame 10 (square at 17.5 and 117.5 of 160 px)
  Image last(80, 60, 3);
  for (int y = 0; y < 60; ++y) {
    std::copy_n(strip.At(4 * 82, y), 3 * 80, last.At(0, y));
  }
  EXPECT_NEAR(RedColumn(last), 117.5 / 2, 2.0);
}

}  // namespace
}  // namespace replanbench::video
