#include "libdata/video/rgb_converter.hpp"

#include <stdexcept>

extern "C" {
#include <libavutil/opt.h>
#include <libavutil/pixfmt.h>
#include <libswscale/swscale.h>
}

namespace timclr::video::detail {

namespace {

// vf_scale's "in_color_matrix=auto": the frame's own matrix, BT.601 when unknown or unsupported by swscale.
const int* yuv_coefficients(int colorspace) {
  if (colorspace < 1 || colorspace > 10 || colorspace == 8) colorspace = AVCOL_SPC_BT470BG;
  return sws_getCoefficients(colorspace);
}

void set_int(SwsContext* sws, const char* name, int64_t value) {
  if (av_opt_set_int(sws, name, value, 0) < 0) throw std::runtime_error(std::string("swscale option ") + name);
}

}  // namespace

RgbConverter::RgbConverter(int width, int height) : width_(width), height_(height) {}

RgbConverter::~RgbConverter() { sws_freeContext(sws_); }

void RgbConverter::rebuild(const AVFrame& frame, const Key& key) {
  sws_freeContext(sws_);
  sws_ = sws_alloc_context();
  if (!sws_) throw std::bad_alloc();
  const int out_w = width_ > 0 ? width_ : frame.width;
  const int out_h = height_ > 0 ? height_ : frame.height;
  set_int(sws_, "srcw", frame.width);
  set_int(sws_, "srch", frame.height);
  set_int(sws_, "src_format", frame.format);
  set_int(sws_, "dstw", out_w);
  set_int(sws_, "dsth", out_h);
  set_int(sws_, "dst_format", AV_PIX_FMT_RGB24);
  set_int(sws_, "sws_flags", SWS_BICUBIC);  // ffmpeg's default for every scaler in a filter graph
  // vf_scale sets the MPEG-2 chroma position (vertically centred, 128/256) for 4:2:0 input explicitly; do the same
  // so that the result never depends on swscale's own default.
  if (frame.format == AV_PIX_FMT_YUV420P) set_int(sws_, "src_v_chr_pos", 128);
  if (sws_init_context(sws_, nullptr, nullptr) < 0) {
    sws_freeContext(sws_);
    sws_ = nullptr;
    throw std::runtime_error("swscale cannot convert this frame format to RGB24");
  }
  // vf_scale's colour handling: the frame's matrix both ways, its range when tagged, swscale's other defaults.
  int *inv_table = nullptr, *table = nullptr;
  int in_full = 0, out_full = 0, brightness = 0, contrast = 0, saturation = 0;
  sws_getColorspaceDetails(sws_, &inv_table, &in_full, &table, &out_full, &brightness, &contrast, &saturation);
  const int* coefficients = yuv_coefficients(frame.colorspace);
  if (frame.color_range != AVCOL_RANGE_UNSPECIFIED) in_full = frame.color_range == AVCOL_RANGE_JPEG;
  sws_setColorspaceDetails(sws_, coefficients, in_full, coefficients, out_full, brightness, contrast, saturation);
  rgb_.create(out_h, out_w, CV_8UC3);
  key_ = key;
}

const cv::Mat& RgbConverter::convert(const AVFrame& frame) {
  const Key key{frame.width, frame.height, frame.format, frame.colorspace, frame.color_range};
  if (!sws_ || !(key == key_)) rebuild(frame, key);
  uint8_t* dst[4] = {rgb_.data, nullptr, nullptr, nullptr};
  int dst_stride[4] = {static_cast<int>(rgb_.step[0]), 0, 0, 0};
  sws_scale(sws_, frame.data, frame.linesize, 0, frame.height, dst, dst_stride);
  return rgb_;
}

}  // namespace timclr::video::detail
