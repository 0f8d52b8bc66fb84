#pragma once
// Frame-exact video decoding (libavformat + libavcodec + libswscale). A frame's index is the count of
// frames the decoder output before it, in presentation order: what `ffmpeg -vf "select=eq(n\,N)" -vsync 0`
// calls N. Container timestamps are only trusted after they have been checked to agree with that count.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace timclr::video {

// threads > 1 gives the same frames as threads = 1 on intact streams; on damaged ones libavcodec's frame-threaded
// error concealment varies from run to run (ffmpeg's own output too), so threads = 1 is the reproducible choice.
struct DecoderOptions {
  int threads = 1;  // libavcodec frame threads; the caller caps it (pipelines parallelise across videos); 0 = auto
  int width = 0;    // output size; 0,0 = native; scaled at decode time with sws_scale (SWS_BICUBIC, like ffmpeg)
  int height = 0;
};

struct VideoInfo {
  std::string path, container, codec;
  int width = 0, height = 0;
  double fps = 0;               // from the stream's average/real frame rate (informational)
  long packets = 0;             // video packets with data (demux only, no decoding)
  long presented = 0;           // of those, the ones not flagged DISCARD: the frame count when index_verified
  std::vector<long> keyframes;  // presentation-order frame indices of keyframes (when the index is verified)
  bool index_verified = false;  // timestamps give a consistent frame index: random access by seeking is safe
  bool has_b_frames = false;
};

// Demux-only probe: reads every packet of the video stream once, decodes nothing. The index is verified when
// every packet has a distinct presentation timestamp, so that the rank of a packet's timestamp is its frame index.
// Throws DataError naming the file if it cannot be opened or has no video stream.
VideoInfo probe_video(const std::string& path);

class VideoReader {
 public:
  // Opens the file, probes it (see probe_video) and opens the decoder. DataError naming the file on failure.
  VideoReader(const std::string& path, DecoderOptions options = {});
  ~VideoReader();
  VideoReader(const VideoReader&) = delete;
  VideoReader& operator=(const VideoReader&) = delete;
  VideoReader(VideoReader&&) noexcept;
  VideoReader& operator=(VideoReader&&) noexcept;

  // What probe_video found. index_verified turns false if decoding ever contradicts the timestamps.
  const VideoInfo& info() const;

  // Delivers each frame whose index is in `wanted` (ascending, unique, >= 0; std::invalid_argument otherwise) as
  // CV_8UC3 RGB at the configured size, and stops after the last one. With a verified index it seeks to the
  // keyframe before a wanted frame instead of decoding a gap that holds a keyframe. Returns the indices delivered
  // (fewer when the video ends early or is truncated). Throws DataError naming file and frame only when the stream
  // cannot be decoded at all. The Mat handed to `sink` is reused: clone it to keep it past the callback.
  // A keyframe that turns out damaged when a seek lands on it is dropped from info().keyframes (its error
  // concealment borrows from earlier frames, which only a sequential decode has) and an earlier one is used.
  std::vector<long> read_frames(const std::vector<long>& wanted,
                                const std::function<void(long index, const cv::Mat& rgb)>& sink);

  // One frame, owned by the caller: seeks to the keyframe at or before `index` and decodes forward, checking
  // the index by timestamps; decodes from the start when the index is not verified. DataError naming file and
  // frame when `index` is past the end.
  cv::Mat read_frame(long index);

  // Number of frames the decoder outputs for the whole stream (what ffmpeg -vsync 0 writes). Decodes everything.
  long count_frames();

  // What decoding has cost so far: frames the decoder output (delivered or skipped), seeks, restarts from the
  // first frame (when timestamps could not be trusted), and packets the decoder rejected (skipped, as ffmpeg does).
  struct Stats {
    long frames_decoded = 0, seeks = 0, restarts = 0, decode_errors = 0;
  };
  Stats stats() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace timclr::video
