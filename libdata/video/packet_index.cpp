#include "libdata/video/packet_index.hpp"

#include <algorithm>

#include "libdata/core/error.hpp"

namespace timclr::video::detail {

long PacketIndex::frame_of(int64_t timestamp) const {
  const auto it = index_of_pts.find(timestamp);
  return it == index_of_pts.end() ? -1 : it->second;
}

long PacketIndex::keyframe_at_or_before(long index) const {
  auto it = std::upper_bound(keyframes.begin(), keyframes.end(), index);
  return it == keyframes.begin() ? -1 : *(it - 1);
}

void PacketIndex::drop_keyframe(long index) {
  keyframes.erase(std::remove(keyframes.begin(), keyframes.end(), index), keyframes.end());
}

void describe_stream(const OpenedVideo& opened, const std::string& path, VideoInfo& info) {
  const AVStream* st = opened.video();
  info.path = path;
  info.container = opened.format->iformat->name;
  info.codec = avcodec_get_name(st->codecpar->codec_id);
  info.width = st->codecpar->width;
  info.height = st->codecpar->height;
  const AVRational rate = st->avg_frame_rate.num > 0 ? st->avg_frame_rate : st->r_frame_rate;
  info.fps = rate.num > 0 && rate.den > 0 ? av_q2d(rate) : 0.0;
  info.has_b_frames = st->codecpar->video_delay > 0;
}

PacketIndex scan_packets(OpenedVideo& opened, VideoInfo& info) {
  struct Stamp {
    int64_t pts;
    bool key;
  };
  std::vector<Stamp> stamps;
  bool every_packet_stamped = true;
  auto packet = make_packet();
  // A read error other than EOF ends the scan like EOF does: a truncated file is indexed up to the damage.
  while (av_read_frame(opened.format.get(), packet.get()) >= 0) {
    const bool ours = packet->stream_index == opened.stream && packet->size > 0;
    // Packets flagged DISCARD (e.g. before an MP4 edit list's start) are decoded but never output as frames.
    if (ours && !(packet->flags & AV_PKT_FLAG_DISCARD)) {
      if (packet->pts == AV_NOPTS_VALUE) every_packet_stamped = false;
      stamps.push_back({packet->pts, (packet->flags & AV_PKT_FLAG_KEY) != 0});
    }
    if (ours) ++info.packets;
    if (ours && !(packet->flags & AV_PKT_FLAG_DISCARD)) ++info.presented;
    av_packet_unref(packet.get());
  }

  PacketIndex index;
  info.keyframes.clear();
  info.index_verified = false;
  if (!every_packet_stamped || stamps.empty()) return index;
  std::sort(stamps.begin(), stamps.end(), [](const Stamp& a, const Stamp& b) { return a.pts < b.pts; });
  for (std::size_t i = 1; i < stamps.size(); ++i)
    if (stamps[i].pts == stamps[i - 1].pts) return index;  // duplicate timestamps: ranks are ambiguous

  index.pts.reserve(stamps.size());
  index.index_of_pts.reserve(stamps.size());
  for (std::size_t i = 0; i < stamps.size(); ++i) {
    index.pts.push_back(stamps[i].pts);
    index.index_of_pts.emplace(stamps[i].pts, static_cast<long>(i));
    if (stamps[i].key) index.keyframes.push_back(static_cast<long>(i));
  }
  // Without a keyframe at frame 0 a seek could land before the first decodable frame: do not trust it.
  index.verified = !index.keyframes.empty() && index.keyframes.front() == 0;
  if (index.verified) {
    info.keyframes = index.keyframes;
    info.index_verified = true;
  }
  return index;
}

VideoInfo probe_video(const std::string& path) {
  auto opened = open_video(path);
  VideoInfo info;
  describe_stream(opened, path, info);
  scan_packets(opened, info);
  return info;
}

}  // namespace timclr::video::detail

namespace timclr::video {

VideoInfo probe_video(const std::string& path) { return detail::probe_video(path); }

}  // namespace timclr::video
