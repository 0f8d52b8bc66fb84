// The deploy API (liblearn/deploy): the ONNX metadata reader, the export metadata's checks, and
// the Detector's input checks, letterbox and mapping back, with a backend whose head maps are
// made by hand. The two real backends against each other: OnnxExport.* (detector_test.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include <nlohmann/json.hpp>

#include "libdata/core/error.hpp"
#include "liblearn/deploy/detector.hpp"
#include "liblearn/deploy/onnx_metadata.hpp"
#include "liblearn/deploy/postprocess.hpp"
#include "liblearn/detect/yolo_loss.hpp"
#include "liblearn/finetune/detector_run.hpp"
#include "support/test_support.hpp"

namespace timclr::deploy {
namespace {

using test::data_error_of;

std::string varint(std::uint64_t v) {
  std::string out;
  do {
    unsigned char byte = v & 0x7f;
    v >>= 7;
    if (v) byte |= 0x80;
    out.push_back(static_cast<char>(byte));
  } while (v);
  return out;
}
std::string field(int number, const std::string& payload) {  // length-delimited
  return varint(static_cast<std::uint64_t>(number) << 3 | 2) + varint(payload.size()) + payload;
}

TEST(OnnxMetadata, ReadsTheEntriesPastOtherFieldsAndNamesTheByteOfDamage) {
  std::string model = varint(1 << 3) + varint(8);  // ir_version 8
  model += field(7, std::string("\x0a\x03"
                                "abc",
                                5));                                 // a graph (skipped)
  model += varint(9 << 3 | 5) + std::string("\x01\x02\x03\x04", 4);  // a 32-bit field
  model += varint(10 << 3 | 1) + std::string(8, '\x7f');             // a 64-bit field
  model += field(14, field(1, "timclr") + field(2, "{\"a\": 1}"));
  model += field(14, field(2, "v") + field(1, "other") + varint(3 << 3) + varint(5));  // unknown field inside
  const auto props = onnx_metadata(model, "m.onnx");
  ASSERT_EQ(props.size(), 2u);
  EXPECT_EQ(props.at("timclr"), "{\"a\": 1}");
  EXPECT_EQ(props.at("other"), "v");
  EXPECT_TRUE(onnx_metadata("", "m.onnx").empty());
  // Damage: a length past the end, a truncated varint, a group, an 11-byte varint.
  EXPECT_NE(data_error_of([&] {
              onnx_metadata(model.substr(0, model.size() - 1), "m.onnx");
            }).find("m.onnx: not an ONNX model (byte "),
            std::string::npos);
  EXPECT_NE(data_error_of([&] { onnx_metadata(std::string("\x08\x80", 2), "m.onnx"); }).find("past the end"),
            std::string::npos);
  EXPECT_NE(data_error_of([&] { onnx_metadata(varint(2 << 3 | 3), "m.onnx"); }).find("wire type 3"), std::string::npos);
  EXPECT_NE(data_error_of([&] { onnx_metadata("\x08" + std::string(10, '\xff') + "\x01", "m.onnx"); }).find("varint"),
            std::string::npos);
}

// The metadata of a 1-class export at 64 px (MYOLOv4's strides 8 and 16, 3 anchors each).
nlohmann::json tiny_metadata() {
  learn::DetectorConfig c;
  c.classes = 1;
  c.anchors = {{16, 24}, {20, 30}, {24, 36}, {40, 60}, {48, 72}, {56, 84}};
  return learn::detector_metadata(c, 64, {7}, {"person"}, InputSpec());
}

TEST(ExportMetadata, ReadsAnExportAndRefusesWhatItCannotRun) {
  const auto m = ExportMetadata::from_json(tiny_metadata(), "d.pt");
  EXPECT_EQ(m.modality, "rgbd");
  EXPECT_EQ(m.size, 64);
  EXPECT_EQ(m.batch, 0);
  EXPECT_EQ(m.strides, (std::vector<int>{8, 16}));
  ASSERT_EQ(m.anchors.size(), 6u);
  EXPECT_EQ(m.anchors[1][1], 30.0f);
  EXPECT_EQ(m.category_id(0), 7);
  EXPECT_EQ(m.detection.score_threshold, NmsConfig::detection().score_threshold);
  EXPECT_EQ(m.evaluation.max_detections, NmsConfig::evaluation().max_detections);
  // The ONNX entry's side and batch win ("dynamic" = any batch).
  auto j = tiny_metadata();
  j["onnx"] = {{"size", 96}, {"batch", "dynamic"}, {"inputs", {"rgb", "depth"}}, {"outputs", {"p3", "p4"}}};
  EXPECT_EQ(ExportMetadata::from_json(j, "d.onnx").size, 96);
  j["onnx"]["batch"] = 4;
  EXPECT_EQ(ExportMetadata::from_json(j, "d.onnx").batch, 4);
  EXPECT_EQ(ExportMetadata::from_json(j, "d.onnx").graph_outputs, (std::vector<std::string>{"p3", "p4"}));
  j["onnx"].erase("inputs");
  EXPECT_NE(data_error_of([&] { ExportMetadata::from_json(j, "d.onnx"); }).find("metadata onnx.inputs"),
            std::string::npos);
  j["onnx"]["inputs"] = {"rgb", "thermal"};
  EXPECT_NE(data_error_of([&] { ExportMetadata::from_json(j, "d.onnx"); }).find("'thermal' is neither rgb nor depth"),
            std::string::npos);
  const auto error = [](const std::function<void(nlohmann::json&)>& change) {
    auto bad = tiny_metadata();
    change(bad);
    return data_error_of([&] { ExportMetadata::from_json(bad, "d.pt"); });
  };
  EXPECT_NE(error([](auto& b) { b["format"] = "x"; }).find("d.pt: not a timclr detector export"), std::string::npos);
  // Found by fuzz_detector_export: a "format" that is not a string threw nlohmann's type_error.
  EXPECT_NE(error([](auto& b) { b["format"] = nlohmann::json::object(); }).find("not a timclr detector export"),
            std::string::npos);
  EXPECT_NE(error([](auto& b) { b["format_version"] = 1; }).find("re-export it"), std::string::npos);
  EXPECT_NE(error([](auto& b) { b["anchors"].erase(0); }).find("metadata anchors: expected 6"), std::string::npos);
  EXPECT_NE(error([](auto& b) { b["size"] = 72; }).find("not a multiple of stride 16"), std::string::npos);
  EXPECT_NE(error([](auto& b) { b["modality"] = "thermal"; }).find("metadata modality"), std::string::npos);
  EXPECT_NE(error([](auto& b) { b["categories"]["names"].push_back("x"); }).find("categories"), std::string::npos);
  EXPECT_NE(error([](auto& b) { b["size"] = 1e30; }).find("metadata size: expected an integer"), std::string::npos);
  EXPECT_NE(error([](auto& b) { b["nms"]["detection"]["iou_threshold"] = 2; }).find("nms.detection.iou_threshold"),
            std::string::npos);
}

// A setting the metadata records has its flag's name, the key config.json gives it too (format
// version 3); a version 2 export, which spelled two of them in snake_case, still reads.
TEST(ExportMetadata, SettingsKeepTheirFlagsNamesAndVersionTwoStillReads) {
  auto meta = tiny_metadata();
  EXPECT_EQ(meta["format_version"], kDetectorFormatVersion);
  for (const char* key : {"modality", "depth-encoding", "fuse-at", "width"}) {
    EXPECT_TRUE(meta.contains(key)) << key;
    const auto& options = learn::finetune_options();
    EXPECT_TRUE(std::any_of(options.begin(), options.end(), [&](const OptionDecl& d) { return d.name == key; }))
        << key << " is not the name of a finetune setting";
  }
  EXPECT_FALSE(meta.contains("fuse_at"));
  EXPECT_FALSE(meta.contains("depth_encoding"));
  auto old = meta;
  old["format_version"] = 2;
  old["fuse_at"] = "c4";
  old["depth_encoding"] = "colorjet";
  old.erase("fuse-at");
  old.erase("depth-encoding");
  EXPECT_EQ(ExportMetadata::from_json(old, "old.pt").depth_encoding, "colorjet");
  EXPECT_EQ(learn::detector_config_of_export(old, "old.pt").fuse_at, learn::Block::c4);
  EXPECT_EQ(learn::detector_config_of_export(meta, "new.pt").fuse_at, learn::DetectorConfig().fuse_at);
  meta["format_version"] = kDetectorFormatVersion + 1;
  EXPECT_NE(data_error_of([&] { ExportMetadata::from_json(meta, "d.pt"); }).find("newer than this version reads (3)"),
            std::string::npos);
  meta["format_version"] = kDetectorFormatVersion;
  meta["depth-encoding"] = 1;
  EXPECT_NE(data_error_of([&] { ExportMetadata::from_json(meta, "d.pt"); }).find("depth-encoding"), std::string::npos);
}

// A backend whose maps are all "nothing here" but one cell: anchor 0 of stride 8 at cell
// (x 3, y 4), t = 0 (centre (0.5 + cell) × 8 = (28, 36), size = the anchor 16 × 24), objectness
// and class logit 5. It keeps the inputs it was given.
class HandMadeBackend : public Backend {
 public:
  HandMadeBackend() : metadata_(ExportMetadata::from_json(tiny_metadata(), "hand-made")) {}
  const ExportMetadata& metadata() const override { return metadata_; }
  std::string name() const override { return "hand-made"; }
  int threads() const override { return 1; }
  std::vector<std::vector<float>> forward(const float* rgb, const float* depth, int batch) override {
    const std::size_t plane = 64 * 64;
    rgb_.assign(rgb, rgb + batch * 3 * plane);
    depth_.assign(depth, depth + batch * plane);
    std::vector<std::vector<float>> maps;
    for (const int cells : {8, 4}) {
      std::vector<float> m(static_cast<std::size_t>(batch) * 3 * 6 * cells * cells, -20.0f);
      for (int b = 0; b < batch; ++b) {
        float* image = m.data() + static_cast<std::size_t>(b) * 3 * 6 * cells * cells;
        const auto at = [&](int k) -> float& { return image[k * cells * cells + 4 * cells + 3]; };
        if (cells == 8)
          for (int k = 0; k < 6; ++k) at(k) = k < 4 ? 0.0f : 5.0f;
      }
      maps.push_back(std::move(m));
    }
    return maps;
  }
  std::vector<float> rgb_, depth_;

 private:
  ExportMetadata metadata_;
};

TEST(Detector, LetterboxesTheImageAndMapsItsBoxesBackToTheSource) {
  auto backend = std::make_unique<HandMadeBackend>();
  auto* seen = backend.get();
  Detector detector(std::move(backend), DetectorOptions());
  // 128 x 64: scale 0.5, resized 64 x 32, placed at pad_y 16.
  const cv::Mat bgr(64, 128, CV_8UC3, cv::Scalar(255, 0, 0));  // pure blue, as OpenCV orders it
  const cv::Mat depth_mm(64, 128, CV_16UC1, cv::Scalar(1500));
  const auto dets = detector.detect(bgr, depth_mm);
  ASSERT_EQ(dets.size(), 1u);
  const float sigma5 = 1.0f / (1.0f + std::exp(-5.0f));
  EXPECT_NEAR(dets[0].score, sigma5 * sigma5, 1e-6);
  EXPECT_EQ(dets[0].category_id, 7);
  // Network box x 20..36, y 24..48 -> source x 40..72, y 16..64.
  EXPECT_NEAR(dets[0].x1, 40, 1e-4);
  EXPECT_NEAR(dets[0].x2, 72, 1e-4);
  EXPECT_NEAR(dets[0].y1, 16, 1e-4);
  EXPECT_NEAR(dets[0].y2, 64, 1e-4);
  // The input: blue is channel 2 of the network's R, G, B; the padding rows are grey 114.
  const InputSpec spec;
  const std::size_t plane = 64 * 64, middle = 32 * 64 + 10, pad = 3 * 64 + 10;
  EXPECT_NEAR(seen->rgb_[2 * plane + middle], (1 - spec.rgb_mean[2]) / spec.rgb_std[2], 1e-5);
  EXPECT_NEAR(seen->rgb_[0 * plane + middle], (0 - spec.rgb_mean[0]) / spec.rgb_std[0], 1e-5);
  EXPECT_NEAR(seen->rgb_[0 * plane + pad], (114 / 255.0f - spec.rgb_mean[0]) / spec.rgb_std[0], 1e-5);
  EXPECT_NEAR(seen->depth_[middle], 1500 / spec.depth_scale_mm, 1e-6);
  EXPECT_EQ(seen->depth_[pad], 0.0f);
  // Depth in metres (CV_32FC1) is the same input; NaN is no reading.
  const auto depth_before = seen->depth_;
  cv::Mat metres(64, 128, CV_32FC1, cv::Scalar(1.5));
  detector.detect(bgr, metres);
  EXPECT_EQ(seen->depth_, depth_before);
  metres.setTo(std::nanf(""));
  detector.detect(bgr, metres);
  EXPECT_EQ(seen->depth_[middle], 0.0f);
  // A call without depth after one with it: the buffer is reused, and its plane is "no reading"
  // everywhere, not the last call's depth.
  detector.detect(bgr, depth_mm);
  ASSERT_NE(seen->depth_[middle], 0.0f);
  detector.detect(bgr, cv::Mat());
  EXPECT_EQ(*std::max_element(seen->depth_.begin(), seen->depth_.end()), 0.0f);
  // R, G, B input when asked.
  DetectorOptions rgb_order;
  rgb_order.bgr = false;
  auto second = std::make_unique<HandMadeBackend>();
  auto* seen2 = second.get();
  Detector rgb_detector(std::move(second), rgb_order);
  rgb_detector.detect(bgr, depth_mm);
  EXPECT_NEAR(seen2->rgb_[0 * plane + middle], (1 - spec.rgb_mean[0]) / spec.rgb_std[0], 1e-5);
  // A score threshold above the box's score leaves nothing.
  DetectorOptions strict;
  strict.score_threshold = 0.999;
  EXPECT_TRUE(Detector(std::make_unique<HandMadeBackend>(), strict).detect(bgr, depth_mm).empty());
  // A batch: one forward pass, each image mapped by its own letterbox.
  const cv::Mat square(64, 64, CV_8UC3, cv::Scalar::all(0));
  const auto batch = detector.detect_batch({bgr, square}, {depth_mm, cv::Mat(64, 64, CV_16UC1, cv::Scalar(0))});
  ASSERT_EQ(batch.size(), 2u);
  ASSERT_EQ(batch[1].size(), 1u);
  EXPECT_NEAR(batch[1][0].x1, 20, 1e-4);
  EXPECT_NEAR(batch[1][0].y1, 24, 1e-4);
}

TEST(Detector, NamesTheImageThatDoesNotFit) {
  Detector detector(std::make_unique<HandMadeBackend>(), DetectorOptions());
  const cv::Mat bgr(48, 64, CV_8UC3, cv::Scalar::all(0));
  EXPECT_NE(data_error_of([&] {
              detector.detect(cv::Mat(48, 64, CV_8UC1), cv::Mat());
            }).find("colour image must be 8-bit with 3 channels (CV_8UC3), not 1 channels"),
            std::string::npos);
  EXPECT_NE(data_error_of([&] {
              detector.detect(bgr, cv::Mat(48, 64, CV_8UC3));
            }).find("depth image must be CV_16UC1 millimetres or CV_32FC1 metres"),
            std::string::npos);
  EXPECT_NE(data_error_of([&] {
              detector.detect(bgr, cv::Mat(47, 64, CV_16UC1));
            }).find("depth image is 64x47 but the colour image is 64x48"),
            std::string::npos);
  EXPECT_NE(data_error_of([&] { detector.detect(cv::Mat(), cv::Mat()); }).find("colour image is empty"),
            std::string::npos);
  EXPECT_NE(data_error_of([&] {
              detector.detect_batch({bgr, cv::Mat(4, 4, CV_16UC1)}, {});
            }).find("colour image 1"),
            std::string::npos);
  EXPECT_NE(data_error_of([&] {
              detector.detect_batch({bgr}, {cv::Mat(), cv::Mat()});
            }).find("1 colour images but 2"),
            std::string::npos);
  DetectorOptions o;
  o.nms = "fast";
  EXPECT_NE(data_error_of([&] { Detector(std::make_unique<HandMadeBackend>(), o); }).find("nms preset 'fast'"),
            std::string::npos);
  o = DetectorOptions();
  o.iou_threshold = 1.5;
  EXPECT_NE(data_error_of([&] { Detector(std::make_unique<HandMadeBackend>(), o); }).find("IoU threshold"),
            std::string::npos);
  // What no backend opens, and a backend not built in.
  test::ScratchDir dir("deploy");
  std::ofstream(dir / "weights.bin") << "x";
  EXPECT_NE(data_error_of([&] { Detector::open(dir / "weights.bin"); }).find("no backend of this build opens it"),
            std::string::npos);
  o = DetectorOptions();
  o.backend = "tensorrt";
  EXPECT_NE(data_error_of([&] { Detector::open(dir / "weights.bin", o); }).find("--backend tensorrt: not built"),
            std::string::npos);
  EXPECT_NE(data_error_of([&] { Detector::open(dir / "missing.onnx"); }).find("no such file"), std::string::npos);
  std::ofstream(dir / "plain.onnx") << field(14, field(1, "producer") + field(2, "pytorch"));
  EXPECT_NE(data_error_of([&] { Detector::open(dir / "plain.onnx"); }).find("without timclr's metadata"),
            std::string::npos);
}

// Two decodes of the head maps exist on purpose: evaluation's (detect/yolo_loss.hpp) runs on
// the training device over a whole batch of tensors; deploy's (postprocess.hpp) is plain C++
// for every backend. They must give the same rows, so AP from `eval --model` and the boxes of
// `detect` follow one rule: here on random logits, 2 images, 2 classes, both strides.
TEST(Decode, EvaluationsTensorDecodeAndDeploysPlainDecodeGiveTheSameRows) {
  torch::manual_seed(11);
  const int classes = 2, side = 96, fields = 5 + classes;
  const std::vector<std::array<float, 2>> anchors = {{10, 13}, {16, 30}, {33, 23}, {30, 61}, {62, 45}, {59, 119}};
  learn::DetectorOutput out;
  for (int s = 0; s < learn::kDetectionScales; ++s) {
    const int cells = side / learn::kDetectionStrides[s];
    out.maps[s] = torch::randn({2, learn::kAnchorsPerScale, cells, cells, fields}) * 3;
  }
  const auto rows = learn::decode(out, anchors).contiguous();
  ASSERT_EQ(rows.dim(), 3);
  for (std::int64_t b = 0; b < 2; ++b) {
    std::vector<torch::Tensor> keep;  // the [A (5 + C), H, W] layout of an exported graph's maps
    std::vector<HeadMap> heads;
    for (int s = 0; s < learn::kDetectionScales; ++s) {
      const auto cells = out.maps[s].size(2);
      keep.push_back(out.maps[s][b].permute({0, 3, 1, 2}).reshape({-1, cells, cells}).contiguous());
      heads.push_back({keep.back().data_ptr<float>(), static_cast<int>(cells), static_cast<int>(cells),
                       learn::kDetectionStrides[s]});
    }
    const auto plain = decode(heads, anchors, learn::kAnchorsPerScale, classes);
    const auto tensor = rows[b];
    ASSERT_EQ(static_cast<std::int64_t>(plain.size()), tensor.numel());
    const auto expected = torch::from_blob(const_cast<float*>(plain.data()), tensor.sizes(), torch::kFloat);
    EXPECT_LT((expected - tensor).abs().max().item<double>(), 1e-3) << "image " << b;
    EXPECT_TRUE(torch::allclose(expected, tensor, /*rtol=*/1e-5, /*atol=*/1e-4)) << "image " << b;
  }
}

}  // namespace
}  // namespace timclr::deploy
