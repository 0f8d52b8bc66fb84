#pragma once
// Synthetic RGB-D sequences that are not NTU RGB+D: the synthetic NTU scene (figures moving in a
// room), with depth already registered to the RGB grid, written in one of the layouts `timclr
// sequences index` reads (schemas/sequences.md):
//   frames  OUT/<name>/rgb/frame_NNNNNN.png + OUT/<name>/depth/frame_NNNNNN.png (16-bit mm)
//   video   OUT/<name>_rgb.avi + OUT/<name>_depth/NNNNNN.png
//   tum     OUT/<name>/rgb.txt, depth.txt (timestamps), rgb/<t>.png, depth/<t>.png (5000 per metre;
//           depth stamps a few ms off the RGB's, one in 20 depth frames missing)
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace timclr::synth {

struct SequenceSynthOptions {
  std::filesystem::path out;
  std::string layout = "frames";
  int sequences = 3;
  int frames = 80;
  cv::Size rgb_size{640, 360};
  cv::Size depth_size;  // empty: the RGB's (registered depth may be smaller, of the same aspect)
  std::uint64_t seed = 0;
};

// Writes the sequences; returns their names. DataError on bad options or unwritable files.
std::vector<std::string> generate_sequences(const SequenceSynthOptions& options);

}  // namespace timclr::synth
