#include "libdata/video/video_reader.hpp"

#include <stdexcept>

#include "libdata/core/error.hpp"
#include "libdata/video/av_handles.hpp"
#include "libdata/video/packet_index.hpp"
#include "libdata/video/rgb_converter.hpp"

namespace timclr::video {

namespace {

// Thrown inside the reader when a seek did not land where the timestamps promised; the reader then stops
// trusting timestamps and decodes from the first frame instead.
struct SeekMissed {};
// Thrown when the keyframe a seek landed on was damaged: its concealment borrowed from frames before it, which a
// sequential decode has and a seek does not. That keyframe is no longer used for seeking; the read is redone.
struct SeekLandedOnDamage {};

bool damaged(const AVFrame& frame) { return frame.decode_error_flags != 0 || (frame.flags & AV_FRAME_FLAG_CORRUPT); }

// A decoder that keeps failing on every call is not going to recover; give up on the stream then.
constexpr long kMaxConsecutiveErrors = 10000;

}  // namespace

class VideoReader::Impl {
 public:
  Impl(const std::string& path, DecoderOptions options)
      : path_(path), options_(options), converter_(options.width, options.height) {
    if ((options.width > 0) != (options.height > 0) || options.width < 0 || options.height < 0)
      fail(Where(path), "output size must be both positive or both 0 (native), got " + std::to_string(options.width) +
                            "x" + std::to_string(options.height));
    auto scan = detail::open_video(path);
    detail::describe_stream(scan, path, info_);
    index_ = detail::scan_packets(scan, info_);
    restart();
    stats_.restarts = 0;
  }

  const VideoInfo& info() const { return info_; }
  const Stats& stats() const { return stats_; }

  std::vector<long> read_frames(const std::vector<long>& wanted,
                                const std::function<void(long, const cv::Mat&)>& sink) {
    for (std::size_t i = 0; i < wanted.size(); ++i)
      if (wanted[i] < 0 || (i > 0 && wanted[i] <= wanted[i - 1]))
        throw std::invalid_argument("read_frames: wanted indices must be >= 0, ascending and unique");
    std::vector<long> delivered;
    std::size_t i = 0;
    while (i < wanted.size()) {
      const long target = wanted[i];
      try {
        position_for(target);
        long index;
        while ((index = next_frame()) >= 0 && index < target) {
        }
        if (index < 0) break;
        if (index != target) throw SeekMissed{};
        sink(target, convert(target));
        delivered.push_back(target);
        ++i;
      } catch (const SeekMissed&) {
        distrust_timestamps();
        restart();
      } catch (const SeekLandedOnDamage&) {
        seek_target_ = -1;  // no seek is landing any more: position_for() picks an earlier keyframe or the start
      }
    }
    if (i < wanted.size() && frames_since_restart_ == 0 && info_.packets > 0)
      fail(Where(path_, -1, wanted[i]), "no frame of the stream could be decoded (" + std::to_string(info_.packets) +
                                            " packets, " + std::to_string(stats_.decode_errors) + " decode errors)");
    return delivered;
  }

  cv::Mat read_frame(long index) {
    if (index < 0) fail(Where(path_, -1, index), "negative frame index");
    cv::Mat out;
    const auto got = read_frames({index}, [&](long, const cv::Mat& rgb) { out = rgb.clone(); });
    if (got.empty()) {
      const long frames = index_.verified ? static_cast<long>(index_.pts.size()) : count_frames();
      fail(Where(path_, -1, index), "frame index past the end of the video (" + std::to_string(frames) + " frames)");
    }
    return out;
  }

  long count_frames() {
    restart();
    while (next_frame() >= 0) {
    }
    return next_;
  }

 private:
  // Fresh demuxer and decoder: the decoder state is exactly that of a sequential decode from the first packet.
  void restart() {
    codec_.reset();
    opened_ = detail::open_video(path_);
    codec_ = detail::open_decoder(opened_, path_, options_.threads);
    next_ = 0;
    frames_since_restart_ = 0;
    draining_ = finished_ = await_key_ = seeked_ = false;
    ++stats_.restarts;
  }

  const cv::Mat& convert(long index) {
    try {
      return converter_.convert(*frame_);
    } catch (const std::runtime_error& e) {
      fail(Where(path_, -1, index), e.what());
    }
  }

  void distrust_timestamps() {
    index_.verified = false;
    info_.index_verified = false;
    info_.keyframes.clear();
  }

  // Moves the decoder so that `target` comes next or later: rewinds when it lies behind, and with a trusted index
  // seeks to the last keyframe at or before it when that keyframe lies ahead of the current position.
  void position_for(long target) {
    if (next_ < 0 && target <= seek_target_) return;  // a seek for this target is still landing
    const long keyframe = index_.verified ? index_.keyframe_at_or_before(target) : -1;
    const bool behind = next_ < 0 || target < next_;
    if (behind && keyframe <= 0) {
      restart();
    } else if (keyframe > 0 && (behind || keyframe > next_)) {
      seek_to_keyframe(keyframe, target);
    }
  }

  void seek_to_keyframe(long keyframe, long target) {
    const int rc = av_seek_frame(opened_.format.get(), opened_.stream, index_.pts[keyframe], AVSEEK_FLAG_BACKWARD);
    if (rc < 0) throw SeekMissed{};
    avcodec_flush_buffers(codec_.get());
    ++stats_.seeks;
    next_ = -1;
    seek_target_ = target;
    seek_keyframe_ = keyframe;
    draining_ = finished_ = false;
    await_key_ = seeked_ = true;
  }

  // Decodes the next frame into frame_ and returns its index, or -1 at the end of the stream.
  long next_frame() {
    if (finished_ || !receive()) return -1;
    ++stats_.frames_decoded;
    ++frames_since_restart_;
    const long by_timestamp = index_.verified ? index_.frame_of(frame_->pts) : -1;
    long index = next_;
    if (next_ < 0) {  // first frame after a seek: only the timestamp can say where we are
      if (by_timestamp < 0 || by_timestamp > seek_target_) throw SeekMissed{};
      index = by_timestamp;
    } else if (index_.verified && by_timestamp != index) {
      // Counting is the truth from the first frame on; after a seek the count itself came from timestamps.
      distrust_timestamps();
      if (seeked_) throw SeekMissed{};
    }
    if (seeked_ && index == seek_keyframe_ && damaged(*frame_)) {
      index_.drop_keyframe(seek_keyframe_);
      info_.keyframes = index_.keyframes;
      throw SeekLandedOnDamage{};
    }
    next_ = index + 1;
    return index;
  }

  // One frame from the decoder, feeding it packets (and skipping those it rejects, as ffmpeg does).
  bool receive() {
    long consecutive_errors = 0;
    for (;;) {
      const int rc = avcodec_receive_frame(codec_.get(), frame_.get());
      if (rc == 0) return true;
      if (rc == AVERROR_EOF || (rc == AVERROR(EAGAIN) && draining_)) {
        finished_ = true;
        return false;
      }
      if (rc != AVERROR(EAGAIN)) {
        ++stats_.decode_errors;
        if (++consecutive_errors > kMaxConsecutiveErrors) {
          finished_ = true;
          return false;
        }
        continue;
      }
      feed_packet();
    }
  }

  void feed_packet() {
    AVPacket* packet = packet_.get();
    for (;;) {
      // Any read error ends the stream like EOF: a truncated file yields the frames before the damage.
      if (av_read_frame(opened_.format.get(), packet) < 0) {
        draining_ = true;
        avcodec_send_packet(codec_.get(), nullptr);
        return;
      }
      const bool usable = packet->stream_index == opened_.stream && packet->size > 0 &&
                          (!await_key_ || (packet->flags & AV_PKT_FLAG_KEY));
      if (usable) {
        await_key_ = false;
        if (avcodec_send_packet(codec_.get(), packet) < 0) ++stats_.decode_errors;
        av_packet_unref(packet);
        return;
      }
      av_packet_unref(packet);
    }
  }

  std::string path_;
  DecoderOptions options_;
  VideoInfo info_;
  detail::PacketIndex index_;
  detail::OpenedVideo opened_;
  detail::CodecHandle codec_;
  detail::PacketHandle packet_ = detail::make_packet();
  detail::FrameHandle frame_ = detail::make_frame();
  detail::RgbConverter converter_;
  Stats stats_;
  long next_ = 0;            // index of the next frame the decoder outputs; -1 after a seek until it lands
  long seek_target_ = -1;    // the frame the last seek aimed for: landing past it means the seek missed
  long seek_keyframe_ = -1;  // the keyframe the last seek went to
  long frames_since_restart_ = 0;
  bool draining_ = false;   // end of input reached, the decoder is emptying its queue
  bool finished_ = false;   // the decoder has no more frames
  bool await_key_ = false;  // after a seek, packets before the first keyframe are dropped
  bool seeked_ = false;     // the current position comes from a seek rather than from counting
};

VideoReader::VideoReader(const std::string& path, DecoderOptions options)
    : impl_(std::make_unique<Impl>(path, options)) {}
VideoReader::~VideoReader() = default;
VideoReader::VideoReader(VideoReader&&) noexcept = default;
VideoReader& VideoReader::operator=(VideoReader&&) noexcept = default;

const VideoInfo& VideoReader::info() const { return impl_->info(); }

std::vector<long> VideoReader::read_frames(const std::vector<long>& wanted,
                                           const std::function<void(long, const cv::Mat&)>& sink) {
  return impl_->read_frames(wanted, sink);
}

cv::Mat VideoReader::read_frame(long index) { return impl_->read_frame(index); }

long VideoReader::count_frames() { return impl_->count_frames(); }

VideoReader::Stats VideoReader::stats() const { return impl_->stats(); }

}  // namespace timclr::video
