#pragma once
// Internal to libdata/video: owning handles for libav* objects and the one place that opens a file's video
// stream, so that every error names the file.
#include <memory>
#include <string>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

namespace timclr::video::detail {

struct FormatCloser {
  void operator()(AVFormatContext* c) const { avformat_close_input(&c); }
};
struct CodecCloser {
  void operator()(AVCodecContext* c) const { avcodec_free_context(&c); }
};
struct PacketFreer {
  void operator()(AVPacket* p) const { av_packet_free(&p); }
};
struct FrameFreer {
  void operator()(AVFrame* f) const { av_frame_free(&f); }
};

using FormatHandle = std::unique_ptr<AVFormatContext, FormatCloser>;
using CodecHandle = std::unique_ptr<AVCodecContext, CodecCloser>;
using PacketHandle = std::unique_ptr<AVPacket, PacketFreer>;
using FrameHandle = std::unique_ptr<AVFrame, FrameFreer>;

// libav's text for an AVERROR code.
std::string av_error_text(int code);

// An opened container with its best video stream located.
struct OpenedVideo {
  FormatHandle format;
  int stream = -1;
  AVStream* video() const { return format->streams[stream]; }
};

// avformat_open_input + avformat_find_stream_info + best video stream; DataError naming `path` on failure.
OpenedVideo open_video(const std::string& path);

// A decoder for the opened stream with `threads` libavcodec threads (0 = auto); DataError naming `path`.
CodecHandle open_decoder(const OpenedVideo& opened, const std::string& path, int threads);

PacketHandle make_packet();
FrameHandle make_frame();

}  // namespace timclr::video::detail
