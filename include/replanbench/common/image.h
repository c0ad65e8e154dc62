// An 8-bit image in row-major order, top row first, channels interleaved (RGB or grey).
//
// Pixels are 8-bit, (x, y) = (column, row), (0, 0) the top-left pixel. Functions are pure and
// thread-safe; an Image is a plain value (not synchronised). Errors: decoding and reading a PNG
// return a Result; WritePng throws InputError naming the file it cannot write; encoding failure
// or an unsupported channel count is a broken invariant (RB_CHECK).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "replanbench/common/error.h"

namespace replanbench {

struct Image {
  int width = 0;
  int height = 0;
  int channels = 3;  // 1 (grey) or 3 (RGB)
  std::vector<std::uint8_t> pixels;

  Image() = default;
  Image(int w, int h, int c) : width(w), height(h), channels(c), pixels(std::size_t(w) * h * c) {}
  bool empty() const { return pixels.empty(); }
  std::uint8_t* At(int x, int y) { return &pixels[(std::size_t(y) * width + x) * channels]; }
  const std::uint8_t* At(int x, int y) const {
    return &pixels[(std::size_t(y) * width + x) * channels];
  }
};

// PNG encoding and decoding (OpenCV imgcodecs). Encoding is deterministic for equal pixels.
std::vector<std::uint8_t> EncodePng(const Image& image);
Result<Image> DecodePng(const std::vector<std::uint8_t>& png);
void WritePng(const Image& image, const std::filesystem::path& file);
Result<Image> ReadPng(const std::filesystem::path& file);

// Standard deviation of the grey level (mean of channels), used to tell a blank render.
double GreyStdDev(const Image& image);

// SHA-256 of the decoded pixels plus the size, hex. Stable across PNG encoders.
std::string PixelHash(const Image& image);

}  // namespace replanbench
