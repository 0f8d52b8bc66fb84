#pragma once
// Internal to libdata/video: decoded frame -> RGB24 cv::Mat at the working size, set up exactly like the scaler
// that ffmpeg's filter graph inserts (vf_scale with flags=bicubic), so that the bytes match `ffmpeg -pix_fmt rgb24`.
// The SwsContext and the output buffer are kept across frames and rebuilt only when the input format changes.
#include <opencv2/core.hpp>

extern "C" {
#include <libavutil/frame.h>
}

struct SwsContext;

namespace timclr::video::detail {

class RgbConverter {
 public:
  // width, height 0,0 = the frame's own size.
  RgbConverter(int width, int height);
  ~RgbConverter();
  RgbConverter(const RgbConverter&) = delete;
  RgbConverter& operator=(const RgbConverter&) = delete;

  // Converts `frame`; the returned Mat (continuous CV_8UC3) is overwritten by the next call.
  const cv::Mat& convert(const AVFrame& frame);

 private:
  struct Key {
    int w = 0, h = 0, format = -1, colorspace = -1, range = -1;
    bool operator==(const Key& o) const {
      return w == o.w && h == o.h && format == o.format && colorspace == o.colorspace && range == o.range;
    }
  };
  void rebuild(const AVFrame& frame, const Key& key);

  int width_, height_;
  Key key_;
  SwsContext* sws_ = nullptr;
  cv::Mat rgb_;
};

}  // namespace timclr::video::detail
