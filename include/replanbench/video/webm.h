// WebM video files (VP8 in a Matroska/WebM container), written and read with FFmpeg's libraries
// (libavcodec, libavformat, libswscale; FFmpeg 5.1 on Debian 12, VP8 through libvpx).
//
//   WebmWriter video("attempt.webm", 320, 240, /*fps=*/10);
//   for (const Image& frame : frames) video.Add(frame);  // RGB, any size: scaled to 320x240
//   video.Close();                                       // writes the trailer
//
// Every browser plays VP8 WebM (report.html's <video> elements). Encoding uses libvpx's
// real-time deadline: a 320x240 frame costs about a millisecond.
//
// Units: pixels, frames per second. Threads: a writer belongs to one thread; ReadWebm is
// thread-safe. Errors: a file that cannot be written or read, or a size out of range, is an
// InputError naming the file; a codec FFmpeg does not provide is an InputError saying so.
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include "replanbench/common/image.h"

namespace replanbench::video {

class WebmWriter {
 public:
  // Opens `file` for a video of `width` x `height` pixels (even sizes, 16..4096) at `fps`
  // frames per second (1..60).
  WebmWriter(const std::filesystem::path& file, int width, int height, int fps);
  ~WebmWriter();  // closes the file if Close was not called (errors then go unreported)
  WebmWriter(const WebmWriter&) = delete;
  WebmWriter& operator=(const WebmWriter&) = delete;

  // Appends one RGB frame; a frame of another size is scaled to the video's.
  void Add(const Image& rgb);
  // Flushes the encoder and writes the trailer; the file is complete afterwards.
  void Close();
  int frames() const { return frames_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int frames_ = 0;
};

// A decoded WebM: its frame size, frame count and, when asked, every frame as RGB.
struct DecodedVideo {
  int width = 0;
  int height = 0;
  int frames = 0;
  double duration_s = 0;      // from the container
  std::vector<Image> images;  // RGB, when ReadWebm's keep_frames
};
DecodedVideo ReadWebm(const std::filesystem::path& file, bool keep_frames = false);

// A motion strip: `count` frames of `frames` spread evenly from the first to the last, scaled
// to `tile_width` (aspect kept) and put side by side with a 2-pixel gap (RGB). Empty frames
// give an empty image.
Image MotionStrip(const std::vector<Image>& frames, int count = 5, int tile_width = 160);

// Nearest-neighbour scaling of an RGB image to `width` x `height`.
Image Resize(const Image& rgb, int width, int height);

}  // namespace replanbench::video
