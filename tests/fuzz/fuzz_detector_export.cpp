// A detector export's metadata as the deploy API reads it: an ONNX file's metadata_props
// (deploy::onnx_export_metadata, what `timclr detect --model FILE.onnx` and
// deploy::Detector::open read before OpenCV sees the graph), or, for an input that starts with
// '{', the metadata JSON itself (deploy::ExportMetadata::from_json, a .pt export's metadata).
#include "liblearn/deploy/onnx_metadata.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace timclr;
  const auto bytes = fuzz::text(data, size);
  fuzz::refuses_or_reads([&] {
    if (!bytes.empty() && bytes[0] == '{') {
      nlohmann::json j;
      try {
        j = nlohmann::json::parse(bytes);
      } catch (const nlohmann::json::exception&) {
        return;  // not JSON: the readers of a .pt never give from_json such a thing
      }
      deploy::ExportMetadata::from_json(j, "detector.pt");
    } else {
      deploy::onnx_export_metadata(bytes, "detector.onnx");
    }
  });
  return 0;
}
