#include "replanbench/common/image.h"

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "replanbench/common/check.h"
#include "replanbench/common/hash.h"

namespace replanbench {

std::vector<std::uint8_t> EncodePng(const Image& image) {
  RB_CHECK(image.channels == 1 || image.channels == 3);
  cv::Mat mat(image.height, image.width, image.channels == 3 ? CV_8UC3 : CV_8UC1,
              const_cast<std::uint8_t*>(image.pixels.data()));
  cv::Mat bgr;
  if (image.channels == 3) {
    cv::cvtColor(mat, bgr, cv::COLOR_RGB2BGR);
  } else {
    bgr = mat;
  }
  std::vector<std::uint8_t> out;
  // run-length strategy: on the webcam renders about 35 % faster than zlib level 3 and within
  // 5 % of its size (bench figures in bench/RESULTS.md)
  RB_CHECK(cv::imencode(
      ".png", bgr, out,
      {cv::IMWRITE_PNG_COMPRESSION, 3, cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_RLE}));
  return out;
}

Result<Image> DecodePng(const std::vector<std::uint8_t>& png) {
  if (png.empty()) return MakeError(ErrorCode::kParse, "empty PNG buffer");
  cv::Mat bgr = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  if (bgr.empty()) return MakeError(ErrorCode::kParse, "not a decodable image");
  if (bgr.depth() != CV_8U) return MakeError(ErrorCode::kParse, "image is not 8-bit");
  Image image;
  image.width = bgr.cols;
  image.height = bgr.rows;
  cv::Mat rgb;
  if (bgr.channels() == 1) {
    image.channels = 1;
    rgb = bgr;
  } else if (bgr.channels() == 3) {
    image.channels = 3;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  } else if (bgr.channels() == 4) {
    image.channels = 3;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGRA2RGB);
  } else {
    return MakeError(ErrorCode::kParse, "unsupported channel count");
  }
  if (!rgb.isContinuous()) rgb = rgb.clone();
  image.pixels.assign(rgb.data, rgb.data + rgb.total() * rgb.elemSize());
  return image;
}

void WritePng(const Image& image, const std::filesystem::path& file) {
  const auto png = EncodePng(image);
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file, std::ios::binary);
  if (!out) throw InputError(file.string() + ": cannot open for writing");
  out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  if (!out) throw InputError(file.string() + ": write failed");
}

Result<Image> ReadPng(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return MakeError(ErrorCode::kIo, file.string() + ": cannot open");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  auto image = DecodePng(bytes);
  if (!image) return MakeError(image.error().code, file.string() + ": " + image.error().message);
  return image;
}

double GreyStdDev(const Image& image) {
  if (image.empty()) return 0.0;
  const std::size_t n = std::size_t(image.width) * image.height;
  double sum = 0.0, sum2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    double g = 0.0;
    for (int c = 0; c < image.channels; ++c) g += image.pixels[i * image.channels + c];
    g /= image.channels;
    sum += g;
    sum2 += g * g;
  }
  const double mean = sum / n;
  return std::sqrt(std::max(0.0, sum2 / n - mean * mean));
}

std::string PixelHash(const Image& image) {
  std::string bytes = std::to_string(image.width) + "x" + std::to_string(image.height) + "x" +
                      std::to_string(image.channels) + ":";
  bytes.append(reinterpret_cast<const char*>(image.pixels.data()), image.pixels.size());
  return Sha256Hex(bytes);
}

}  // namespace replanbench
