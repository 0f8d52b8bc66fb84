#include "libdata/video/av_handles.hpp"

#include <cstdlib>
#include <mutex>

#include "libdata/core/error.hpp"

extern "C" {
#include <libavutil/log.h>
}

namespace timclr::video::detail {

namespace {

// libav logs every damaged macroblock to stderr; a cache build over 100k videos would drown in it. Decode errors
// are counted and reported by the reader instead. TIMCLR_AV_LOG=1 keeps libav's own messages for debugging.
void quiet_libav_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    const char* keep = std::getenv("TIMCLR_AV_LOG");
    if (!keep || std::string(keep) != "1") av_log_set_level(AV_LOG_FATAL);
  });
}

}  // namespace

std::string av_error_text(int code) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(code, text, sizeof(text));
  return text;
}

OpenedVideo open_video(const std::string& path) {
  quiet_libav_once();
  OpenedVideo out;
  AVFormatContext* raw = nullptr;
  if (int rc = avformat_open_input(&raw, path.c_str(), nullptr, nullptr); rc < 0)
    fail(Where(path), "cannot open video: " + av_error_text(rc));
  out.format.reset(raw);
  if (int rc = avformat_find_stream_info(raw, nullptr); rc < 0)
    fail(Where(path), "cannot read stream parameters: " + av_error_text(rc));
  out.stream = av_find_best_stream(raw, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  if (out.stream < 0) fail(Where(path), "no video stream (container " + std::string(raw->iformat->name) + ")");
  return out;
}

CodecHandle open_decoder(const OpenedVideo& opened, const std::string& path, int threads) {
  const AVCodecParameters* par = opened.video()->codecpar;
  const AVCodec* codec = avcodec_find_decoder(par->codec_id);
  if (!codec) fail(Where(path), std::string("no decoder for codec ") + avcodec_get_name(par->codec_id));
  CodecHandle ctx(avcodec_alloc_context3(codec));
  if (!ctx) throw std::bad_alloc();
  if (int rc = avcodec_parameters_to_context(ctx.get(), par); rc < 0)
    fail(Where(path), "bad codec parameters: " + av_error_text(rc));
  // Like the ffmpeg CLI: the packet time base lets the decoder reorder timestamps with frames.
  ctx->pkt_timebase = opened.video()->time_base;
  ctx->thread_count = threads < 0 ? 1 : threads;
  if (int rc = avcodec_open2(ctx.get(), codec, nullptr); rc < 0)
    fail(Where(path), std::string("cannot open ") + codec->name + " decoder: " + av_error_text(rc));
  return ctx;
}

PacketHandle make_packet() {
  PacketHandle p(av_packet_alloc());
  if (!p) throw std::bad_alloc();
  return p;
}

FrameHandle make_frame() {
  FrameHandle f(av_frame_alloc());
  if (!f) throw std::bad_alloc();
  return f;
}

}  // namespace timclr::video::detail
