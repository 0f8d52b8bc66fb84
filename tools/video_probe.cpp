// timclr video probe: what the decoder sees in a video (container, codec, frame count by decoding, keyframes).
#include <iostream>
#include <sstream>

#include "libdata/video/video_reader.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

namespace {

std::string joined(const std::vector<long>& values) {
  std::ostringstream out;
  for (std::size_t i = 0; i < values.size(); ++i) out << (i ? "," : "") << values[i];
  return out.str();
}

}  // namespace

int video_probe(int argc, char** argv) {
  po::options_description options("options");
  options.add_options()("video", po::value<std::string>()->required(), "video file")(
      "threads", po::value<int>()->default_value(1), "decoder threads for the frame count (0 = auto)");
  po::positional_options_description positional;
  positional.add("video", 1);
  auto parsed = parse(argc, argv, "timclr video probe VIDEO [--threads N]", options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    video::DecoderOptions decoder;
    decoder.threads = parsed.vm["threads"].as<int>();
    video::VideoReader reader(parsed.vm["video"].as<std::string>(), decoder);
    const long frames = reader.count_frames();
    const auto& info = reader.info();  // after decoding: index_verified also reflects what decoding saw
    std::cout << "path " << info.path << "\ncontainer " << info.container << "\ncodec " << info.codec << "\nsize "
              << info.width << "x" << info.height << "\nfps " << info.fps << "\npackets " << info.packets << "\nframes "
              << frames << "\nb_frames " << (info.has_b_frames ? "yes" : "no") << "\nindex_verified "
              << (info.index_verified ? "yes" : "no") << "\nkeyframes " << joined(info.keyframes) << "\n";
    if (reader.stats().decode_errors > 0) std::cout << "decode_errors " << reader.stats().decode_errors << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
