#pragma once
// Writes RGB frames to a video file through libavformat/libavcodec (the synthetic datasets'
// encoder; the container comes from the file extension, e.g. ".avi").
#include <memory>
#include <string>

#include <opencv2/core.hpp>

namespace timclr::synth {

struct EncoderOptions {
  std::string codec = "mpeg4";  // any libavcodec encoder name
  int fps = 30;
  int gop = 15;      // keyframe interval
  int b_frames = 0;  // B-frames between references
  int quality = 4;   // fixed quantiser (codecs that take one); lower is better
};

class VideoEncoder {
 public:
  // DataError naming the file when the container or codec cannot be opened.
  VideoEncoder(const std::string& path, int width, int height, const EncoderOptions& options = {});
  ~VideoEncoder();
  VideoEncoder(const VideoEncoder&) = delete;
  VideoEncoder& operator=(const VideoEncoder&) = delete;

  // Appends one frame: CV_8UC3 in RGB order, exactly width x height.
  void write(const cv::Mat& rgb);
  // Flushes the encoder and writes the trailer; called by the destructor if not called before.
  void finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace timclr::synth
