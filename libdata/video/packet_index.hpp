#pragma once
// Internal to libdata/video: the demux-only scan behind probe_video and the reader's seeks. It maps each
// packet's presentation timestamp to a frame index (its rank among all timestamps), which is only trusted
// (`verified`) when every packet carries a distinct timestamp.
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "libdata/video/av_handles.hpp"
#include "libdata/video/video_reader.hpp"

namespace timclr::video::detail {

struct PacketIndex {
  bool verified = false;
  std::vector<int64_t> pts;                        // by frame index, stream time base
  std::vector<long> keyframes;                     // frame indices, ascending
  std::unordered_map<int64_t, long> index_of_pts;  // inverse of `pts`
  long frame_of(int64_t timestamp) const;          // -1 when unknown
  long keyframe_at_or_before(long index) const;    // -1 when none
  void drop_keyframe(long index);                  // no longer a seek target (e.g. found damaged)
};

// Reads every packet of the video stream of `opened` (which is left at its end). Fills the demux-only fields
// of `info` (packets, keyframes, index_verified, ...) and returns the timestamp index.
PacketIndex scan_packets(OpenedVideo& opened, VideoInfo& info);

// Container, codec, size, rate and B-frame fields of `info` from the opened stream's parameters.
void describe_stream(const OpenedVideo& opened, const std::string& path, VideoInfo& info);

}  // namespace timclr::video::detail
