#include "episode/video.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace ulna::episode {
namespace {

std::string av_error(int err) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(err, buf, sizeof buf);
  return buf;
}

}  // namespace

struct VideoWriter::Impl {
  std::string path, partial;  ///< the file asked for; the one written until finish() renames it
  int width = 0, height = 0;
  AVFormatContext* fmt = nullptr;
  AVCodecContext* enc = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  bool finished = false, opened_io = false;

  [[noreturn]] void fail(const std::string& what, int err = 0) const {
    throw std::runtime_error(path + ": " + what + (err ? " (" + av_error(err) + ")" : ""));
  }

  void drain(bool flushing) {
    while (true) {
      const int r = avcodec_receive_packet(enc, packet);
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
      if (r < 0) fail("encoding failed", r);
      av_packet_rescale_ts(packet, enc->time_base, stream->time_base);
      packet->stream_index = stream->index;
      const int w = av_interleaved_write_frame(fmt, packet);
      if (w < 0) fail("cannot write a frame", w);
      (void)flushing;
    }
  }

  /// Closes the output (the temporary file complete or not).
  int close_io() noexcept {
    const int r = fmt && opened_io ? avio_closep(&fmt->pb) : 0;
    opened_io = false;
    return r;
  }

  ~Impl() {
    sws_freeContext(sws);
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&enc);
    close_io();
    if (fmt) avformat_free_context(fmt);
    std::error_code ec;
    if (!partial.empty()) std::filesystem::remove(partial, ec);  // not renamed: cut short
  }
};

VideoWriter::VideoWriter(const std::string& path, int width, int height, double fps) : impl_(std::make_unique<Impl>()) {
  Impl& I = *impl_;
  I.path = path;
  I.partial = path + ".partial";
  I.width = width;
  I.height = height;
  if (width <= 0 || height <= 0 || width % 2 || height % 2) I.fail("frame size must be even and positive");
  if (!(fps > 0) || !std::isfinite(fps)) I.fail("frame rate must be positive");
  av_log_set_level(AV_LOG_ERROR);  // not the encoder's statistics on stderr
  int r = avformat_alloc_output_context2(&I.fmt, nullptr, nullptr, path.c_str());
  if (r < 0 || !I.fmt) I.fail("no container for this file name (use .mp4 or .mkv)", r);
  const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
  if (!codec) codec = avcodec_find_encoder(AV_CODEC_ID_H264);
  if (!codec) codec = avcodec_find_encoder(AV_CODEC_ID_MPEG4);
  if (!codec) I.fail("FFmpeg has neither an H.264 nor an MPEG-4 encoder");
  I.stream = avformat_new_stream(I.fmt, nullptr);
  I.enc = avcodec_alloc_context3(codec);
  if (!I.stream || !I.enc) I.fail("out of memory");
  const int rate = static_cast<int>(std::lround(fps * 1000));
  I.enc->width = width;
  I.enc->height = height;
  I.enc->pix_fmt = AV_PIX_FMT_YUV420P;
  I.enc->time_base = AVRational{1000, rate};
  I.enc->framerate = AVRational{rate, 1000};
  I.enc->gop_size = 50;
  if (std::string(codec->name) == "libx264") {
    av_opt_set(I.enc->priv_data, "preset", "veryfast", 0);
    av_opt_set(I.enc->priv_data, "crf", "20", 0);
  } else {
    I.enc->bit_rate = 8'000'000;
  }
  if (I.fmt->oformat->flags & AVFMT_GLOBALHEADER) I.enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  r = avcodec_open2(I.enc, codec, nullptr);
  if (r < 0) I.fail(std::string("cannot open the encoder ") + codec->name, r);
  r = avcodec_parameters_from_context(I.stream->codecpar, I.enc);
  if (r < 0) I.fail("cannot set the stream's parameters", r);
  I.stream->time_base = I.enc->time_base;
  if (!(I.fmt->oformat->flags & AVFMT_NOFILE)) {
    r = avio_open(&I.fmt->pb, I.partial.c_str(), AVIO_FLAG_WRITE);
    if (r < 0) I.fail("cannot create the file", r);
    I.opened_io = true;
  }
  r = avformat_write_header(I.fmt, nullptr);
  if (r < 0) I.fail("cannot write the header", r);
  I.frame = av_frame_alloc();
  I.packet = av_packet_alloc();
  if (!I.frame || !I.packet) I.fail("out of memory");
  I.frame->format = AV_PIX_FMT_YUV420P;
  I.frame->width = width;
  I.frame->height = height;
  r = av_frame_get_buffer(I.frame, 0);
  if (r < 0) I.fail("cannot allocate a frame", r);
  I.sws =
      sws_getContext(width, height, AV_PIX_FMT_RGB24, width, height, AV_PIX_FMT_YUV420P, SWS_BILINEAR, nullptr, nullptr, nullptr);
  if (!I.sws) I.fail("cannot convert RGB to YUV");
}

VideoWriter::~VideoWriter() = default;  // Impl removes the temporary file unless finish() renamed it

void VideoWriter::add(const std::uint8_t* rgb) {
  Impl& I = *impl_;
  int r = av_frame_make_writable(I.frame);
  if (r < 0) I.fail("cannot write a frame", r);
  const std::uint8_t* src[1] = {rgb};
  const int stride[1] = {3 * I.width};
  sws_scale(I.sws, src, stride, 0, I.height, I.frame->data, I.frame->linesize);
  I.frame->pts = frames_++;
  r = avcodec_send_frame(I.enc, I.frame);
  if (r < 0) I.fail("cannot encode a frame", r);
  I.drain(false);
}

void VideoWriter::finish() {
  Impl& I = *impl_;
  if (I.finished) return;
  I.finished = true;
  const int r = avcodec_send_frame(I.enc, nullptr);
  if (r < 0 && r != AVERROR_EOF) I.fail("cannot flush the encoder", r);
  I.drain(true);
  const int w = av_write_trailer(I.fmt);
  if (w < 0) I.fail("cannot write the trailer", w);
  const bool had_io = I.opened_io;
  if (const int c = I.close_io(); c < 0) I.fail("cannot write the file", c);
  if (had_io) {
    std::error_code ec;
    std::filesystem::rename(I.partial, I.path, ec);
    if (ec) I.fail("cannot rename " + I.partial + " to it (" + ec.message() + ")");
  }
  I.partial.clear();
}

std::string VideoWriter::codec() const { return impl_->enc && impl_->enc->codec ? impl_->enc->codec->name : "?"; }

}  // namespace ulna::episode
