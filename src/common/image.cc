#include "replanbench/common/image.h"

#include <png.h>

#include <cmath>
#include <csetjmp>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "replanbench/common/check.h"
#include "replanbench/common/hash.h"

namespace replanbench {

namespace {

void AppendPngBytes(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + n);
}

void FlushNothing(png_structp) {}

}  // namespace

std::vector<std::uint8_t> EncodePng(const Image& image) {
  RB_CHECK(image.channels == 1 || image.channels == 3);
  RB_CHECK(image.pixels.size() == std::size_t(image.width) * image.height * image.channels);
  std::vector<std::uint8_t> out;
  out.reserve(image.pixels.size() / 4);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  RB_CHECK(png != nullptr);
  png_infop info = png_create_info_struct(png);
  // libpng reports its errors (out of memory only, for a valid image) by longjmp: nothing
  // between here and the end needs a destructor
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    RB_CHECK_MSG(false, "libpng could not encode the image");
  }
  png_set_write_fn(png, &out, AppendPngBytes, FlushNothing);
  png_set_IHDR(png, info, image.width, image.height, 8,
               image.channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  // no row filter, zlib level 3: the renders' flat regions compress as well unfiltered, and
  // skipping the adaptive filter search makes the encoding about 2.5x faster than OpenCV's
  // default (bench/RESULTS.md, "Captures")
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
  png_set_compression_level(png, 3);
  png_write_info(png, info);
  const std::size_t row = std::size_t(image.width) * image.channels;
  for (int r = 0; r < image.height; ++r) {
    png_write_row(png, const_cast<png_bytep>(image.pixels.data() + r * row));
  }
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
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
