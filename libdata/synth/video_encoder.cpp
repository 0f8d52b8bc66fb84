#include "libdata/synth/video_encoder.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include "libdata/core/error.hpp"

namespace timclr::synth {

struct VideoEncoder::State {
  std::string path;
  int width = 0, height = 0;
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  long next_pts = 0;
  bool finished = false;

  ~State() {
    sws_freeContext(sws);
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&codec);
    if (format) {
      if (!(format->oformat->flags & AVFMT_NOFILE)) avio_closep(&format->pb);
      avformat_free_context(format);
    }
  }

  void check(int rc, const char* what) const {
    if (rc < 0) {
      char msg[AV_ERROR_MAX_STRING_SIZE] = {};
      av_strerror(rc, msg, sizeof msg);
      fail(Where(path), std::string(what) + ": " + msg);
    }
  }

  void drain() {
    for (;;) {
      const int rc = avcodec_receive_packet(codec, packet);
      if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return;
      check(rc, "encoding failed");
      av_packet_rescale_ts(packet, codec->time_base, stream->time_base);
      packet->stream_index = stream->index;
      check(av_interleaved_write_frame(format, packet), "writing a packet failed");
    }
  }
};

VideoEncoder::VideoEncoder(const std::string& path, int width, int height, const EncoderOptions& options)
    : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.path = path;
  s.width = width;
  s.height = height;
  s.check(avformat_alloc_output_context2(&s.format, nullptr, nullptr, path.c_str()), "unknown container");
  const AVCodec* codec = avcodec_find_encoder_by_name(options.codec.c_str());
  if (!codec) fail(Where(path), "encoder '" + options.codec + "' is not available in this FFmpeg");
  s.stream = avformat_new_stream(s.format, nullptr);
  s.codec = avcodec_alloc_context3(codec);
  s.codec->width = width;
  s.codec->height = height;
  s.codec->pix_fmt = AV_PIX_FMT_YUV420P;
  s.codec->time_base = AVRational{1, options.fps};
  s.codec->framerate = AVRational{options.fps, 1};
  s.codec->gop_size = options.gop;
  s.codec->max_b_frames = options.b_frames;
  s.codec->thread_count = 1;
  s.codec->flags |= AV_CODEC_FLAG_QSCALE | AV_CODEC_FLAG_CLOSED_GOP;
  s.codec->global_quality = FF_QP2LAMBDA * options.quality;
  if (s.format->oformat->flags & AVFMT_GLOBALHEADER) s.codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  // A closed GOP (every GOP decodable on its own, as seeking assumes) needs scene-cut detection off.
  AVDictionary* codec_options = nullptr;
  av_dict_set(&codec_options, "sc_threshold", "1000000000", 0);
  const int opened = avcodec_open2(s.codec, codec, &codec_options);
  av_dict_free(&codec_options);
  s.check(opened, "cannot open encoder");
  s.check(avcodec_parameters_from_context(s.stream->codecpar, s.codec), "codec parameters");
  s.stream->time_base = s.codec->time_base;
  if (!(s.format->oformat->flags & AVFMT_NOFILE))
    s.check(avio_open(&s.format->pb, path.c_str(), AVIO_FLAG_WRITE), "cannot create file");
  s.check(avformat_write_header(s.format, nullptr), "cannot write header");
  s.frame = av_frame_alloc();
  s.frame->format = AV_PIX_FMT_YUV420P;
  s.frame->width = width;
  s.frame->height = height;
  s.check(av_frame_get_buffer(s.frame, 0), "frame buffer");
  s.packet = av_packet_alloc();
  s.sws = sws_getContext(width, height, AV_PIX_FMT_RGB24, width, height, AV_PIX_FMT_YUV420P, SWS_BICUBIC, nullptr,
                         nullptr, nullptr);
}

VideoEncoder::~VideoEncoder() {
  try {
    finish();
  } catch (...) {  // a destructor must not throw; finish() reports errors to explicit callers
  }
}

void VideoEncoder::write(const cv::Mat& rgb) {
  State& s = *state_;
  if (rgb.type() != CV_8UC3 || rgb.cols != s.width || rgb.rows != s.height)
    fail(Where(s.path, -1, s.next_pts), "frame must be CV_8UC3 of the encoder's size");
  s.check(av_frame_make_writable(s.frame), "frame not writable");
  const uint8_t* src[1] = {rgb.data};
  const int src_stride[1] = {static_cast<int>(rgb.step)};
  sws_scale(s.sws, src, src_stride, 0, s.height, s.frame->data, s.frame->linesize);
  s.frame->pts = s.next_pts++;
  s.check(avcodec_send_frame(s.codec, s.frame), "encoding failed");
  s.drain();
}

void VideoEncoder::finish() {
  State& s = *state_;
  if (s.finished) return;
  s.finished = true;
  s.check(avcodec_send_frame(s.codec, nullptr), "flushing the encoder failed");
  s.drain();
  s.check(av_write_trailer(s.format), "cannot write trailer");
}

}  // namespace timclr::synth
