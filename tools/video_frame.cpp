// timclr video frame: writes one decoded frame as PNG, to check what the decoder delivers for an index.
#include <iostream>
#include <regex>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/video/video_reader.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

int video_frame(int argc, char** argv) {
  po::options_description options("options");
  options.add_options()("video", po::value<std::string>()->required(), "video file")(
      "index", po::value<long>()->required(), "frame index (0-based, presentation order, as ffmpeg's select n)")(
      "size", po::value<std::string>()->default_value(""), "output size WxH (default: native)")(
      "out", po::value<std::string>()->required(), "PNG file to write");
  po::positional_options_description positional;
  positional.add("video", 1);
  auto parsed =
      parse(argc, argv, "timclr video frame VIDEO --index N [--size WxH] --out frame.png", options, positional);
  if (parsed.exit) return parsed.status;
  return guarded([&] {
    video::DecoderOptions decoder;
    const std::string size = parsed.vm["size"].as<std::string>();
    std::smatch m;
    if (!size.empty()) {
      if (!std::regex_match(size, m, std::regex(R"((\d+)x(\d+))")) || std::stoi(m[1]) <= 0 || std::stoi(m[2]) <= 0)
        fail("--size must be WxH with positive integers, e.g. 640x360; got '" + size + "'");
      decoder.width = std::stoi(m[1]);
      decoder.height = std::stoi(m[2]);
    }
    video::VideoReader reader(parsed.vm["video"].as<std::string>(), decoder);
    const long index = parsed.vm["index"].as<long>();
    cv::Mat bgr;
    cv::cvtColor(reader.read_frame(index), bgr, cv::COLOR_RGB2BGR);  // imwrite expects BGR
    std::vector<uchar> png;
    if (!cv::imencode(".png", bgr, png)) fail("cannot encode frame " + std::to_string(index) + " as PNG");
    const std::string out = parsed.vm["out"].as<std::string>();
    write_file_atomic(out, std::string(png.begin(), png.end()));
    std::cout << "frame " << index << " (" << bgr.cols << "x" << bgr.rows << ") -> " << out << "\n";
    return 0;
  });
}

}  // namespace timclr::cli
