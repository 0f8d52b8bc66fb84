// Sequential decode of every frame of a video through timclr::video::VideoReader (decode + sws_scale to RGB24 at
// the requested size, sink does nothing). Prints frames, seconds and frames per second; best of --repeat runs.
// usage: bench_decode VIDEO [--threads N] [--size WxH] [--repeat R]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>

#include "libdata/core/error.hpp"
#include "libdata/video/video_reader.hpp"

namespace {

int usage() {
  std::cerr << "usage: bench_decode VIDEO [--threads N] [--size WxH] [--repeat R]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::string video = argv[1];
  timclr::video::DecoderOptions options;
  int repeat = 1;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--threads") {
      options.threads = std::stoi(value);
    } else if (flag == "--repeat") {
      repeat = std::stoi(value);
    } else if (flag == "--size" && std::sscanf(value.c_str(), "%dx%d", &options.width, &options.height) == 2) {
    } else {
      return usage();
    }
  }
  try {
    double best = 1e30;
    long frames = 0;
    for (int run = 0; run < repeat; ++run) {
      const auto start = std::chrono::steady_clock::now();
      timclr::video::VideoReader reader(video, options);  // opening and the packet scan are part of the cost
      const double open_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      // Every index up to well past the packet count: read_frames stops at the end of the stream.
      std::vector<long> all(static_cast<std::size_t>(2 * reader.info().packets + 16));
      for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<long>(i);
      unsigned checksum = 0;
      frames = static_cast<long>(
          reader.read_frames(all, [&](long, const cv::Mat& rgb) { checksum += rgb.data[rgb.total() / 2]; }).size());
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      best = std::min(best, seconds);
      std::fprintf(stderr, "run %d: %ld frames in %.3f s (open + packet scan %.3f s, checksum %u)\n", run + 1, frames,
                   seconds, open_seconds, checksum);
    }
    std::printf("frames %ld\nseconds %.3f\nfps %.1f\n", frames, best, frames / best);
  } catch (const timclr::DataError& e) {
    std::cerr << "bench_decode: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
