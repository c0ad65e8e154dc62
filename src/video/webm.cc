#include "replanbench/video/webm.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <string>

#include "replanbench/common/check.h"

namespace replanbench::video {

namespace {

std::string AvError(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(code, buf, sizeof(buf));
  return buf;
}

[[noreturn]] void Fail(const std::filesystem::path& file, const std::string& what, int code) {
  throw InputError(file.string() + ": " + what + (code < 0 ? ": " + AvError(code) : ""));
}

// one owner per FFmpeg handle
struct CodecDeleter {
  void operator()(AVCodecContext* c) const { avcodec_free_context(&c); }
};
struct FrameDeleter {
  void operator()(AVFrame* f) const { av_frame_free(&f); }
};
struct PacketDeleter {
  void operator()(AVPacket* p) const { av_packet_free(&p); }
};
struct SwsDeleter {
  void operator()(SwsContext* s) const { sws_freeContext(s); }
};
struct InputDeleter {
  void operator()(AVFormatContext* f) const { avformat_close_input(&f); }
};
using CodecPtr = std::unique_ptr<AVCodecContext, CodecDeleter>;
using FramePtr = std::unique_ptr<AVFrame, FrameDeleter>;
using PacketPtr = std::unique_ptr<AVPacket, PacketDeleter>;
using SwsPtr = std::unique_ptr<SwsContext, SwsDeleter>;

}  // namespace

struct WebmWriter::Impl {
  std::filesystem::path file;
  AVFormatContext* out = nullptr;  // freed in the destructor (with its AVIOContext)
  AVStream* stream = nullptr;
  CodecPtr codec;
  FramePtr frame;
  PacketPtr packet;
  SwsPtr sws;
  int width = 0, height = 0;
  bool header_written = false, closed = false;

  ~Impl() {
    if (out) {
      if (out->pb) avio_closep(&out->pb);
      avformat_free_context(out);
    }
  }

  // sends `f` (null: flush) and writes every packet the encoder gives back
  void Encode(const AVFrame* f) {
    int rc = avcodec_send_frame(codec.get(), f);
    if (rc < 0) Fail(file, "encoding a frame", rc);
    while ((rc = avcodec_receive_packet(codec.get(), packet.get())) >= 0) {
      av_packet_rescale_ts(packet.get(), codec->time_base, stream->time_base);
      packet->stream_index = stream->index;
      rc = av_interleaved_write_frame(out, packet.get());
      if (rc < 0) Fail(file, "writing a packet", rc);
    }
    if (rc != AVERROR(EAGAIN) && rc != AVERROR_EOF) Fail(file, "encoding", rc);
  }
};

WebmWriter::WebmWriter(const std::filesystem::path& file, int width, int height, int fps)
    : impl_(std::make_unique<Impl>()) {
  Impl& v = *impl_;
  v.file = file;
  if (width < 16 || height < 16 || width > 4096 || height > 4096 || width % 2 || height % 2) {
    throw InputError(file.string() + ": a video size must be even and within 16..4096, found " +
                     std::to_string(width) + "x" + std::to_string(height));
  }
  if (fps < 1 || fps > 60) {
    throw InputError(file.string() + ": frames per second must be 1..60, found " +
                     std::to_string(fps));
  }
  v.width = width;
  v.height = height;
  av_log_set_level(AV_LOG_ERROR);  // no banner from libvpx on every file
  const AVCodec* vp8 = avcodec_find_encoder(AV_CODEC_ID_VP8);
  if (!vp8) throw InputError("FFmpeg's libavcodec has no VP8 encoder (libvpx)");
  int rc = avformat_alloc_output_context2(&v.out, nullptr, "webm", file.string().c_str());
  if (rc < 0 || !v.out) Fail(file, "no WebM muxer", rc);
  v.stream = avformat_new_stream(v.out, nullptr);
  RB_CHECK(v.stream != nullptr);
  v.codec.reset(avcodec_alloc_context3(vp8));
  RB_CHECK(v.codec != nullptr);
  AVCodecContext* c = v.codec.get();
  c->width = width;
  c->height = height;
  c->pix_fmt = AV_PIX_FMT_YUV420P;
  c->time_base = AVRational{1, fps};
  c->framerate = AVRational{fps, 1};
  c->gop_size = 4 * fps;
  c->bit_rate = 400000;
  c->thread_count = 1;
  if (v.out->oformat->flags & AVFMT_GLOBALHEADER) c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  // libvpx's real-time deadline, constant quality: fast and small for rendered frames
  av_opt_set(c->priv_data, "deadline", "realtime", 0);
  av_opt_set(c->priv_data, "cpu-used", "8", 0);
  av_opt_set_int(c->priv_data, "crf", 10, 0);
  rc = avcodec_open2(c, vp8, nullptr);
  if (rc < 0) Fail(file, "opening the VP8 encoder", rc);
  rc = avcodec_parameters_from_context(v.stream->codecpar, c);
  if (rc < 0) Fail(file, "codec parameters", rc);
  v.stream->time_base = c->time_base;
  rc = avio_open(&v.out->pb, file.string().c_str(), AVIO_FLAG_WRITE);
  if (rc < 0) Fail(file, "cannot open for writing", rc);
  rc = avformat_write_header(v.out, nullptr);
  if (rc < 0) Fail(file, "writing the WebM header", rc);
  v.header_written = true;
  v.frame.reset(av_frame_alloc());
  v.packet.reset(av_packet_alloc());
  RB_CHECK(v.frame && v.packet);
  v.frame->format = c->pix_fmt;
  v.frame->width = width;
  v.frame->height = height;
  rc = av_frame_get_buffer(v.frame.get(), 0);
  if (rc < 0) Fail(file, "a frame buffer", rc);
  v.sws.reset(sws_getContext(width, height, AV_PIX_FMT_RGB24, width, height, AV_PIX_FMT_YUV420P,
                             SWS_BILINEAR, nullptr, nullptr, nullptr));
  RB_CHECK(v.sws != nullptr);
}

WebmWriter::~WebmWriter() {
  if (impl_ && impl_->header_written && !impl_->closed) {
    try {
      Close();
    } catch (const std::exception&) {  // a destructor reports nothing; Close() does
    }
  }
}

void WebmWriter::Add(const Image& rgb) {
  Impl& v = *impl_;
  RB_CHECK_MSG(!v.closed, "WebmWriter::Add after Close");
  RB_CHECK_MSG(rgb.channels == 3 && !rgb.empty(), "WebmWriter::Add takes an RGB image");
  const Image sized =
      rgb.width == v.width && rgb.height == v.height ? Image() : Resize(rgb, v.width, v.height);
  const Image& src = sized.empty() ? rgb : sized;
  const int rc = av_frame_make_writable(v.frame.get());
  if (rc < 0) Fail(v.file, "a writable frame", rc);
  const std::uint8_t* planes[1] = {src.pixels.data()};
  const int strides[1] = {3 * v.width};
  sws_scale(v.sws.get(), planes, strides, 0, v.height, v.frame->data, v.frame->linesize);
  v.frame->pts = frames_++;
  v.Encode(v.frame.get());
}

void WebmWriter::Close() {
  Impl& v = *impl_;
  if (v.closed) return;
  v.closed = true;
  v.Encode(nullptr);
  const int rc = av_write_trailer(v.out);
  if (rc < 0) Fail(v.file, "writing the WebM trailer", rc);
  avio_closep(&v.out->pb);
}

DecodedVideo ReadWebm(const std::filesystem::path& file, bool keep_frames) {
  AVFormatContext* raw = nullptr;
  int rc = avformat_open_input(&raw, file.string().c_str(), nullptr, nullptr);
  if (rc < 0) Fail(file, "cannot open as a video", rc);
  std::unique_ptr<AVFormatContext, InputDeleter> in(raw);
  rc = avformat_find_stream_info(in.get(), nullptr);
  if (rc < 0) Fail(file, "no stream information", rc);
  const int index = av_find_best_stream(in.get(), AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  if (index < 0) Fail(file, "no video stream", index);
  const AVCodecParameters* par = in->streams[index]->codecpar;
  const AVCodec* dec = avcodec_find_decoder(par->codec_id);
  if (!dec) Fail(file, "no decoder for its codec", 0);
  CodecPtr codec(avcodec_alloc_context3(dec));
  RB_CHECK(codec != nullptr);
  avcodec_parameters_to_context(codec.get(), par);
  rc = avcodec_open2(codec.get(), dec, nullptr);
  if (rc < 0) Fail(file, "opening the decoder", rc);
  DecodedVideo out;
  out.width = par->width;
  out.height = par->height;
  if (in->duration > 0) out.duration_s = static_cast<double>(in->duration) / AV_TIME_BASE;
  FramePtr frame(av_frame_alloc());
  PacketPtr packet(av_packet_alloc());
  SwsPtr sws;
  auto drain = [&] {
    while ((rc = avcodec_receive_frame(codec.get(), frame.get())) >= 0) {
      ++out.frames;
      if (!keep_frames) continue;
      if (!sws) {
        sws.reset(sws_getContext(
            frame->width, frame->height, static_cast<AVPixelFormat>(frame->format), frame->width,
            frame->height, AV_PIX_FMT_RGB24, SWS_BILINEAR, nullptr, nullptr, nullptr));
      }
      Image img(frame->width, frame->height, 3);
      std::uint8_t* planes[1] = {img.pixels.data()};
      const int strides[1] = {3 * img.width};
      sws_scale(sws.get(), frame->data, frame->linesize, 0, frame->height, planes, strides);
      out.images.push_back(std::move(img));
    }
  };
  while (av_read_frame(in.get(), packet.get()) >= 0) {
    if (packet->stream_index == index) {
      rc = avcodec_send_packet(codec.get(), packet.get());
      if (rc < 0) Fail(file, "decoding", rc);
      drain();
    }
    av_packet_unref(packet.get());
  }
  avcodec_send_packet(codec.get(), nullptr);
  drain();
  return out;
}

Image Resize(const Image& rgb, int width, int height) {
  Image out(width, height, rgb.channels);
  for (int y = 0; y < height; ++y) {
    const int sy = std::min(rgb.height - 1, y * rgb.height / height);
    for (int x = 0; x < width; ++x) {
      const int sx = std::min(rgb.width - 1, x * rgb.width / width);
      std::copy_n(rgb.At(sx, sy), rgb.channels, out.At(x, y));
    }
  }
  return out;
}

Image MotionStrip(const std::vector<Image>& frames, int count, int tile_width) {
  if (frames.empty() || count < 1) return {};
  const int n = std::min<int>(count, static_cast<int>(frames.size()));
  const Image& first = frames.front();
  const int tile_height = std::max(1, tile_width * first.height / std::max(1, first.width));
  constexpr int kGap = 2;
  Image strip(n * tile_width + (n - 1) * kGap, tile_height, 3);
  std::fill(strip.pixels.begin(), strip.pixels.end(), 255);
  for (int i = 0; i < n; ++i) {
    const std::size_t k = n == 1 ? 0 : std::size_t(i) * (frames.size() - 1) / (n - 1);
    const Image tile = Resize(frames[k], tile_width, tile_height);
    for (int y = 0; y < tile_height; ++y) {
      std::copy_n(tile.At(0, y), 3 * tile_width, strip.At(i * (tile_width + kGap), y));
    }
  }
  return strip;
}

}  // namespace replanbench::video
