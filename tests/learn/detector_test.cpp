// MYOLOv4: NMS against a brute-force reference and torchvision, CIoU against torchvision, the box
// path exact without training (targets -> logits -> decode -> NMS -> un-letterbox -> COCO AP 1),
// weight transfer from a pretrain export, and `timclr finetune` / `eval` / `detect` end to end.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <fstream>
#include <map>
#include <thread>

#include <torch/torch.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "learn/learn_fixture.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/random.hpp"
#include "libdata/eval/coco_evaluator.hpp"
#include "libdata/shards/detection_shard_reader.hpp"
#include "liblearn/backbones/rgbd_encoder.hpp"
#include "liblearn/core/runtime.hpp"
#include "liblearn/detect/anchors.hpp"
#include "liblearn/detect/myolov4.hpp"
#include "liblearn/detect/nms.hpp"
#include "liblearn/detect/yolo_loss.hpp"
#include "liblearn/finetune/detector_eval.hpp"
#include "liblearn/finetune/detector_run.hpp"
#include "liblearn/io/state_dict.hpp"
#include "support/test_support.hpp"

namespace timclr::learn {
namespace {

namespace fs = std::filesystem;
using test::learn_detection_fixture;
using test::run_command;
using test::run_timclr;
using test::ScratchDir;

// Random boxes x1, y1, x2, y2 in a 100 x 100 field, scores on 8 levels (many ties), 3 classes.
struct RandomBoxes {
  torch::Tensor boxes, scores, classes;
};
RandomBoxes random_boxes(int n, std::uint64_t seed, bool distinct_scores) {
  SplitMix64 rng(seed);
  std::vector<float> b, s;
  std::vector<std::int64_t> c;
  for (int i = 0; i < n; ++i) {
    const float x = static_cast<float>(rng.uniform() * 80), y = static_cast<float>(rng.uniform() * 80);
    const float w = static_cast<float>(2 + rng.uniform() * 30), h = static_cast<float>(2 + rng.uniform() * 30);
    b.insert(b.end(), {x, y, x + w, y + h});
    s.push_back(distinct_scores ? static_cast<float>(rng.uniform()) : static_cast<float>(rng.next() % 8) / 8.0f);
    c.push_back(static_cast<std::int64_t>(rng.next() % 3));
  }
  return {torch::tensor(b).view({n, 4}), torch::tensor(s), torch::tensor(c, torch::kLong)};
}

// NMS from its definition, written apart from nms(): repeatedly take the best remaining box
// (highest score, lowest index on a tie), keep it, drop every remaining box of its class whose
// IoU with it is above the threshold.
std::vector<std::int64_t> brute_force_nms(const RandomBoxes& r, double threshold) {
  const auto b = r.boxes.accessor<float, 2>();
  const auto s = r.scores.accessor<float, 1>();
  const auto c = r.classes.accessor<std::int64_t, 1>();
  std::vector<bool> left(static_cast<std::size_t>(r.boxes.size(0)), true);
  std::vector<std::int64_t> kept;
  while (true) {
    std::int64_t best = -1;
    for (std::int64_t i = 0; i < r.boxes.size(0); ++i)
      if (left[i] && (best < 0 || s[i] > s[best])) best = i;
    if (best < 0) break;
    kept.push_back(best);
    left[best] = false;
    for (std::int64_t j = 0; j < r.boxes.size(0); ++j) {
      if (!left[j] || c[j] != c[best]) continue;
      const double iw = std::max(0.0f, std::min(b[best][2], b[j][2]) - std::max(b[best][0], b[j][0]));
      const double ih = std::max(0.0f, std::min(b[best][3], b[j][3]) - std::max(b[best][1], b[j][1]));
      const double inter = iw * ih;
      const double area_b = (b[best][2] - b[best][0]) * (b[best][3] - b[best][1]);
      const double area_j = (b[j][2] - b[j][0]) * (b[j][3] - b[j][1]);
      if (inter / (area_b + area_j - inter) > threshold) left[j] = false;
    }
  }
  return kept;
}

TEST(Nms, MatchesBruteForceWithTies) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed)
    for (const double threshold : {0.0, 0.3, 0.5, 0.65, 0.9}) {
      const auto r = random_boxes(400, seed, /*distinct_scores=*/false);
      const auto keep = nms(r.boxes, r.scores, threshold, r.classes);
      const std::vector<std::int64_t> got(keep.data_ptr<std::int64_t>(), keep.data_ptr<std::int64_t>() + keep.size(0));
      const auto want = brute_force_nms(r, threshold);
      EXPECT_EQ(got, want) << "seed " << seed << ", IoU threshold " << threshold;
      EXPECT_GT(want.size(), 3u);
    }
}

TEST(Nms, SelectDetectionsAppliesTheScoreThresholdClassesAndCap) {
  // Rows cx, cy, w, h, objectness, p(class 0), p(class 1).
  const auto rows = torch::tensor({10.f,  10.f, 4.f, 4.f, 0.9f, 0.9f, 0.8f,   // both classes pass
                                   10.5f, 10.f, 4.f, 4.f, 0.8f, 0.9f, 0.0f,   // suppressed by row 0 (class 0)
                                   50.f,  50.f, 4.f, 4.f, 0.5f, 0.4f, 0.0f,   // 0.2
                                   80.f,  80.f, 4.f, 4.f, 0.1f, 0.1f, 0.1f})  // 0.01: below 0.25
                        .view({4, 7});
  NmsConfig c = NmsConfig::detection();
  c.score_threshold = 0.1;
  auto d = select_detections(rows, c);
  ASSERT_EQ(d.size(), 3u);
  EXPECT_NEAR(d[0].score, 0.81, 1e-6);
  EXPECT_EQ(d[0].cls, 0);
  EXPECT_NEAR(d[1].score, 0.72, 1e-6);
  EXPECT_EQ(d[1].cls, 1);
  EXPECT_NEAR(d[2].score, 0.2, 1e-6);
  EXPECT_NEAR(d[0].x1, 8.0, 1e-6);
  EXPECT_NEAR(d[0].y2, 12.0, 1e-6);
  c.max_detections = 1;
  EXPECT_EQ(select_detections(rows, c).size(), 1u);
  c = NmsConfig::detection();
  EXPECT_EQ(select_detections(rows, c).size(), 2u);  // 0.25: the 0.2 and 0.01 rows go
}

TEST(Reference, CiouAndNmsMatchTorchvision) {
  if (test::torch_python().empty()) GTEST_SKIP() << "python3-torch / python3-torchvision not installed";
  ScratchDir dir("det-reference");
  torch::manual_seed(3);
  const auto a = torch::cat({torch::rand({500, 2}) * 50, torch::rand({500, 2}) * 20 + 0.5}, 1);
  const auto b = torch::cat({a.narrow(1, 0, 2) + torch::randn({500, 2}) * 5, torch::rand({500, 2}) * 20 + 0.5}, 1);
  const auto r = random_boxes(300, 11, /*distinct_scores=*/true);
  StateDict d;
  d.tensors = {{"a", a},
               {"b", b},
               {"ciou", complete_iou(a, b)},
               {"boxes", r.boxes},
               {"scores", r.scores},
               {"classes", r.classes},
               {"iou", torch::tensor(0.5)},
               {"keep", nms(r.boxes, r.scores, 0.5, r.classes)}};
  write_state_dict(dir / "det.pt", d);
  const auto res = run_command(test::torch_python() + " " + test::reference_script() + " detection " +
                               (dir / "det.pt").string() + " 2>&1");
  EXPECT_EQ(res.status, 0) << res.output;
}

// The logit whose sigmoid is p.
float logit(double p) { return static_cast<float>(std::log(p / (1 - p))); }

TEST(BoxPath, TargetsAsLogitsGiveApOneThroughDecodeNmsAndUnletterbox) {
  const shards::DetectionShardReader reader(learn_detection_fixture() / "test");
  const int size = reader.image_size();
  // Anchors fitted to the data, so every box has an anchor within the 4x size ratio.
  std::vector<std::array<float, 2>> sizes;
  for (std::size_t i = 0; i < reader.size(); ++i)
    for (const auto& bx : reader.read_labels(i).boxes) sizes.push_back({bx[2], bx[3]});
  const auto anchors = fit_anchors(sizes).anchors;
  YoloLossConfig config;
  config.anchor_iou = 1.0;         // best anchor only ...
  config.neighbour_cells = false;  // ... in its own cell: one positive per box
  const int classes = 2;           // a second class that never occurs: category ids must still map
  std::vector<eval::CocoDetection> detections;
  std::size_t boxes = 0, collisions = 0;
  for (std::size_t i = 0; i < reader.size(); ++i) {
    const auto r = reader.read_labels(i);
    std::vector<float> rows;
    for (const auto& bx : r.boxes)
      rows.insert(rows.end(), {0.f, 0.f, bx[0] + bx[2] / 2, bx[1] + bx[3] / 2, bx[2], bx[3]});
    boxes += r.boxes.size();
    const auto k = static_cast<std::int64_t>(r.boxes.size());
    const auto box_rows = torch::tensor(rows).view({k, 6});
    DetectorOutput out;
    std::array<std::array<std::int64_t, 2>, kDetectionScales> grids{};
    for (int s = 0; s < kDetectionScales; ++s) {
      const std::int64_t g = size / kDetectionStrides[s];
      grids[s] = {g, g};
      out.maps[s] = torch::full({1, kAnchorsPerScale, g, g, 5 + classes}, -12.0f);
    }
    const auto targets = build_targets(box_rows, anchors, grids, config);
    std::int64_t positives = 0;
    for (int s = 0; s < kDetectionScales; ++s) {
      const auto& t = targets[s];
      auto map = out.maps[s].accessor<float, 5>();
      for (std::int64_t p = 0; p < t.batch.size(0); ++p) {
        const auto a = t.anchor[p].item<std::int64_t>(), y = t.gy[p].item<std::int64_t>(),
                   x = t.gx[p].item<std::int64_t>();
        if (map[0][a][y][x][4] > 0) ++collisions;  // two boxes on one cell and anchor: the later wins
        const auto box = t.box[p], wh = t.anchor_wh[p];
        map[0][a][y][x][0] = logit((box[0].item<double>() + 0.5) / 2);
        map[0][a][y][x][1] = logit((box[1].item<double>() + 0.5) / 2);
        map[0][a][y][x][2] = logit(std::sqrt(box[2].item<double>() / wh[0].item<double>()) / 2);
        map[0][a][y][x][3] = logit(std::sqrt(box[3].item<double>() / wh[1].item<double>()) / 2);
        map[0][a][y][x][4] = 12;
        map[0][a][y][x][5 + t.cls[p].item<std::int64_t>()] = 12;
        ++positives;
      }
    }
    EXPECT_EQ(positives, k) << "image " << i << ": every box has exactly one positive";
    const auto loss = yolo_loss(out, box_rows, anchors, config);
    EXPECT_LT(loss.box.item<double>(), 1e-4) << "image " << i << ": 1 - CIoU of the exact logits";
    const auto rows_decoded = decode(out, anchors);
    const auto dets = select_detections(rows_decoded[0], NmsConfig::evaluation());
    const std::vector<int> category_ids{reader.category_ids()[0], 999};
    const auto mapped = to_source(dets, r.letterbox, r.source_width, r.source_height, r.image_id, category_ids);
    detections.insert(detections.end(), mapped.begin(), mapped.end());
  }
  ASSERT_GT(boxes, 20u);
  ASSERT_EQ(collisions, 0u) << "the fixture has two boxes on one cell and anchor; the test cannot be exact";
  const eval::CocoEvaluator evaluator(shard_ground_truth(reader));
  const auto m = evaluator.evaluate(detections);
  EXPECT_NEAR(m.stats[eval::AP], 1.0, 1e-9);
  EXPECT_NEAR(m.stats[eval::AP75], 1.0, 1e-9);
  EXPECT_NEAR(m.stats[eval::AP50], 1.0, 1e-9);
}

TEST(MYoloV4, OutputShapesForEveryModalityAndFusionPoint) {
  DetectorConfig c;
  c.width = 0.125;
  c.classes = 3;
  c.anchors = {{4, 5}, {6, 8}, {9, 12}, {14, 18}, {20, 24}, {30, 40}};
  for (const std::string modality : {"rgbd", "rgb", "depth"})
    for (const std::string fuse : {"c3", "c4", "c5"})
      for (const std::string enc : {"raw", "colorjet"}) {
        c.modality = modality;
        c.fuse_at = parse_block(fuse);
        c.depth_encoding = enc;
        MYoloV4 m(c);
        const auto out = m->forward(torch::rand({2, 3, 64, 96}), torch::rand({2, 1, 64, 96}));
        EXPECT_EQ(out.maps[0].sizes(), (std::vector<std::int64_t>{2, 3, 8, 12, 8})) << modality << " " << fuse;
        EXPECT_EQ(out.maps[1].sizes(), (std::vector<std::int64_t>{2, 3, 4, 6, 8})) << modality << " " << fuse;
      }
}

// Every BatchNorm of every layout folds into its conv, and the folded model's maps, NCHW and
// channels-last, equal the unfolded one's to 1e-4 of their scale, with BN statistics far from
// the identity.
TEST(MYoloV4, FoldedBatchNormsGiveTheSameMapsForEveryLayout) {
  DetectorConfig c;
  c.width = 0.125;
  c.classes = 2;
  c.anchors = {{4, 5}, {6, 8}, {9, 12}, {14, 18}, {20, 24}, {30, 40}};
  torch::manual_seed(3);
  for (const std::string modality : {"rgbd", "rgb", "depth"})
    for (const std::string fuse : {"c3", "c4", "c5"}) {
      c.modality = modality;
      c.fuse_at = parse_block(fuse);
      c.depth_encoding = modality == "depth" ? "colorjet" : "raw";
      MYoloV4 m(c);
      int bns = 0;
      {
        torch::NoGradGuard no_grad;
        for (auto& module : m->modules(false))
          if (auto* bn = module->as<BatchNorm>()) {
            bn->running_mean.uniform_(-0.5, 0.5);
            bn->running_var.uniform_(0.2, 3);
            bn->weight.uniform_(0.5, 1.5);
            bn->bias.uniform_(-0.3, 0.3);
            ++bns;
          }
      }
      m->eval();
      torch::NoGradGuard no_grad;
      const auto rgb = torch::rand({2, 3, 64, 64}), depth = torch::rand({2, 1, 64, 64});
      const auto want = m->forward(rgb, depth);
      EXPECT_EQ(fold_batch_norms(*m), bns) << modality << " " << fuse;
      EXPECT_EQ(fold_batch_norms(*m), 0) << "folding twice folds nothing";
      const auto folded = m->forward(rgb, depth);
      m->set_memory_format(at::MemoryFormat::ChannelsLast);
      const auto channels_last = m->forward(rgb, depth);
      for (const auto* got : {&folded, &channels_last})
        for (int s = 0; s < kDetectionScales; ++s) {
          const double scale = std::max(1.0, want.maps[s].abs().max().item<double>());
          EXPECT_LE((got->maps[s] - want.maps[s]).abs().max().item<double>() / scale, 1e-4) << modality << " " << fuse;
          EXPECT_TRUE(got->maps[s].is_contiguous());
        }
      m->train();
      EXPECT_THROW(m->forward(rgb, depth), c10::Error) << "a folded model refuses to train";
    }
}

TEST(MYoloV4, InitFromAnExportCopiesTheEncoderTensorsExactly) {
  ScratchDir dir("det-init");
  // An export as `pretrain export` writes it: the RgbdEncoder's state under its names.
  torch::manual_seed(5);
  RgbdEncoder encoder(EncoderConfig{0.125, Block::c3});
  StateDict exported;
  exported.tensors = named_state(*encoder);
  exported.metadata = {{"format", "timclr-encoder"}};
  write_state_dict(dir / "encoder.pt", exported);
  DetectorConfig c;
  c.width = 0.125;
  c.anchors = {{4, 5}, {6, 8}, {9, 12}, {14, 18}, {20, 24}, {30, 40}};
  MYoloV4 m(c);
  std::ostringstream log;
  std::vector<std::string> skipped;
  for (const auto* branch : {"rgb", "depth", "fusion"}) {
    const auto report = init_detector_branch(*m, dir / "encoder.pt", branch, log);
    skipped.insert(skipped.end(), report.skipped.begin(), report.skipped.end());
  }
  // The paper's layout: the encoder's backbones are the detector's C1-C3, so every exported
  // rgb.* and depth.* tensor is loaded; only the fused C5 (rgbd.layer4) goes unused.
  for (const auto& name : skipped) EXPECT_EQ(name.rfind("rgbd.layer4.", 0), 0u) << name << " was skipped";
  EXPECT_FALSE(skipped.empty());
  const auto state = named_state(*m);
  std::size_t compared = 0;
  for (const auto& [name, t] : state) {
    const bool mfef = name.rfind("rgb.", 0) == 0 || name.rfind("depth.", 0) == 0 || name.rfind("fusion.", 0) == 0 ||
                      name.rfind("rgbd.", 0) == 0;
    if (!mfef) continue;
    ASSERT_TRUE(exported.tensors.count(name)) << name << " is not an encoder name";
    EXPECT_TRUE(torch::equal(t, exported.tensors.at(name))) << name;
    ++compared;
  }
  EXPECT_GT(compared, 100u);
  EXPECT_NE(log.str().find("init fusion from"), std::string::npos) << log.str();
  for (const auto& [name, t] : exported.tensors) {
    if (name.rfind("rgb.", 0) == 0 || name.rfind("depth.", 0) == 0) {
      EXPECT_TRUE(state.count(name)) << name << " of the export has no place in the detector";
    }
  }
  // Another width does not fit: a hard error naming the tensors.
  DetectorConfig wide = c;
  wide.width = 0.25;
  MYoloV4 other(wide);
  try {
    init_detector_branch(*other, dir / "encoder.pt", "rgb", log);
    FAIL() << "a width mismatch loaded";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("do not fit"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("rgb.conv1.weight"), std::string::npos) << e.what();
  }
}

TEST(MYoloV4, AnRgbOnlyExportInitialisesTheDepthBranch) {
  // CJ-MYOLOv4 (MoCo v3 pretrained): the ColorJet depth branch takes an RGB encoder's weights
  // as they are; a raw-depth branch takes them with conv1 averaged over the colour channels.
  ScratchDir dir("det-init-rgb-only");
  torch::manual_seed(6);
  RgbdEncoder encoder(EncoderConfig{0.125, Block::c3});
  StateDict exported;
  for (const auto& [name, t] : named_state(*encoder))
    if (name.rfind("rgb.", 0) == 0) exported.tensors[name] = t;
  exported.metadata = {{"format", "timclr-encoder"}};
  write_state_dict(dir / "encoder.pt", exported);
  for (const char* encoding : {"colorjet", "raw"}) {
    DetectorConfig c;
    c.width = 0.125;
    c.depth_encoding = encoding;
    c.anchors = {{4, 5}, {6, 8}, {9, 12}, {14, 18}, {20, 24}, {30, 40}};
    MYoloV4 m(c);
    std::ostringstream log;
    const auto report = init_detector_branch(*m, dir / "encoder.pt", "depth", log);
    EXPECT_TRUE(report.mismatched.empty());
    EXPECT_NE(log.str().find("its RGB trunk initialises the depth branch"), std::string::npos) << log.str();
    const auto state = named_state(*m);
    std::size_t compared = 0;
    for (const auto& [name, t] : exported.tensors) {
      const std::string depth = "depth." + name.substr(4);
      ASSERT_TRUE(state.count(depth)) << depth;
      if (std::string(encoding) == "raw" && name == "rgb.conv1.weight")
        EXPECT_TRUE(torch::allclose(state.at(depth), t.mean(1, true))) << depth;
      else
        EXPECT_TRUE(torch::equal(state.at(depth), t)) << depth;
      ++compared;
    }
    EXPECT_GT(compared, 20u);
    // The RGB branch of an RGB-only export is still the plain case.
    EXPECT_FALSE(init_detector_branch(*m, dir / "encoder.pt", "rgb", log).loaded.empty());
  }
}

std::vector<nlohmann::json> metrics(const fs::path& run) { return test::read_metrics(run); }

// A tiny finetune: width 1/8, 64 px, batch 4, nominal batch 8, one thread (bit-exact).
// `overrides` replace or add flags; a flag mapped to "-" is a bare switch, to "" left out.
std::string tiny_finetune(const fs::path& out, const std::map<std::string, std::string>& overrides = {}) {
  const auto f = learn_detection_fixture();
  std::map<std::string, std::string> flags = {{"--data", (f / "train").string()},
                                              {"--out", out.string()},
                                              {"--size", "64"},
                                              {"--width", "0.125"},
                                              {"--batch", "4"},
                                              {"--nominal-batch", "8"},
                                              {"--epochs", "40"},
                                              {"--warmup-epochs", "1"},
                                              {"--threads", "1"},
                                              {"--data-threads", "1"},
                                              {"--checkpoint-every", "3"}};
  for (const auto& [k, v] : overrides) flags[k] = v;
  std::string cmd = "finetune --quiet";
  for (const auto& [k, v] : flags)
    if (!v.empty()) cmd += " " + k + (v == "-" ? "" : " " + v);  // "" drops a default flag
  return cmd;
}

// --channels-last true (what auto picks on CUDA) trains the same network in NHWC: the losses of
// the first two steps (the second after one update) match NCHW's to float rounding (measured:
// 4e-7 and 5e-7 relative; oneDNN's NHWC kernels sum in another order). Later steps drift apart
// as they do between 1 and 2 threads in NCHW (0.3 % at step 4 there), which says nothing about
// the layout. The checkpoint's tensors are stored contiguous, so its files do not depend on it.
TEST(Finetune, ChannelsLastTrainsTheSameNetworkAndStoresContiguousTensors) {
  ScratchDir dir("finetune-nhwc");
  const std::map<std::string, std::string> opts = {{"--max-steps", "2"}};
  auto nhwc = opts;
  nhwc["--channels-last"] = "true";
  ASSERT_EQ(run_timclr(tiny_finetune(dir / "nchw", opts)).status, 0);
  const auto res = run_timclr(tiny_finetune(dir / "nhwc", nhwc));
  ASSERT_EQ(res.status, 0) << res.output;
  const auto a = test::read_metrics(dir / "nchw"), b = test::read_metrics(dir / "nhwc");
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_NEAR(a[i]["loss"].get<double>(), b[i]["loss"].get<double>(), 1e-5 * a[i]["loss"].get<double>())
        << "step " << i + 1;
  EXPECT_NE(a[0]["loss"].get<double>(), b[0]["loss"].get<double>())
      << "NHWC gave NCHW's loss to the last bit: the layout did not change";
  const auto model = test::checkpoint_model(dir / "nhwc" / "checkpoint.pt");
  std::size_t convs = 0;
  for (const auto& [name, t] : model) {
    EXPECT_TRUE(t.is_contiguous()) << name;
    convs += t.dim() == 4;
  }
  EXPECT_GT(convs, 10u);
  EXPECT_EQ(read_json(dir / "nhwc" / "config.json")["channels-last"], "true");
}

TEST(Finetune, TrainsResumesExactlyEvaluatesAndDetects) {
  ScratchDir dir("finetune");
  const auto straight = dir / "straight", resumed = dir / "resumed";
  const std::map<std::string, std::string> opts = {{"--max-steps", "8"}};
  auto res = run_timclr(tiny_finetune(straight, opts));
  ASSERT_EQ(res.status, 0) << res.output;
  for (const auto* file : {"config.json", "checkpoint.pt", "metrics.jsonl", "loss.png"})
    EXPECT_TRUE(fs::exists(straight / file)) << file;
  const auto config = read_json(straight / "config.json");
  EXPECT_EQ(config["learner"], "myolov4");
  EXPECT_EQ(parse_anchors(config["anchors"].get<std::string>()).size(), 6u);
  // The same run killed with SIGKILL after step 4 or later (checkpoints every 3), then resumed:
  // the same losses bit for bit.
  const auto started = run_command(std::string(TIMCLR_BINARY) + " " + tiny_finetune(resumed, opts) + " > " +
                                   (dir / "log").string() + " 2>&1 & echo $!");
  const int pid = std::stoi(started.output);
  for (int i = 0; i < 1200 && metrics(resumed).size() < 4; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  ::kill(pid, SIGKILL);
  run_command("while kill -0 " + std::to_string(pid) + " 2>/dev/null; do sleep 0.05; done");
  auto resume = opts;
  resume["--resume"] = "-";
  res = run_timclr(tiny_finetune(resumed, resume));
  ASSERT_EQ(res.status, 0) << res.output;
  const auto a = metrics(straight), b = metrics(resumed);
  ASSERT_EQ(a.size(), 8u);
  ASSERT_EQ(b.size(), 8u);
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_EQ(a[i]["loss"].get<double>(), b[i]["loss"].get<double>()) << "step " << i + 1;
  // Another setting on --resume is named.
  resume["--lr"] = "0.02";
  res = run_timclr(tiny_finetune(resumed, resume));
  EXPECT_NE(res.status, 0);
  EXPECT_NE(res.output.find("another --lr"), std::string::npos) << res.output;

  // The COCO -> target chain: a finetuned run's RGB branch starts a new detector; the rest is new.
  auto chain = opts;
  chain["--max-steps"] = "1";
  chain["--init-rgb"] = straight.string();
  res = run_timclr(tiny_finetune(dir / "chain", chain) + " 2>&1");
  ASSERT_EQ(res.status, 0) << res.output;
  EXPECT_NE(res.output.find("init rgb from " + straight.string() + ": 60 loaded"), std::string::npos) << res.output;
  EXPECT_EQ(res.output.find("init depth"), std::string::npos) << res.output;

  // eval on shards and on the dataset's test split; both name the 12 pycocotools lines.
  const auto f = learn_detection_fixture();
  res = run_timclr("eval --model " + straight.string() + " --data " + (f / "test").string() + " --out " +
                   (dir / "m.json").string() + " --pr-plot " + (dir / "pr.png").string() + " --results " +
                   (dir / "dt.json").string());
  ASSERT_EQ(res.status, 0) << res.output;
  EXPECT_NE(res.output.find("Average Precision  (AP) @[ IoU=0.50:0.95 | area=   all | maxDets=100 ]"),
            std::string::npos)
      << res.output;
  // Output that is not a terminal gets the summary line, never carriage-return redraws.
  EXPECT_EQ(res.output.find('\r'), std::string::npos) << res.output;
  EXPECT_NE(res.output.find("timclr eval: 12 images in"), std::string::npos) << res.output;
  EXPECT_TRUE(fs::exists(dir / "pr.png"));
  // The results file scores the same through `eval coco`.
  res = run_timclr("eval --model " + straight.string() + " --data " + (f / "split.json").string() +
                   " --split test --out " + (dir / "m2.json").string());
  ASSERT_EQ(res.status, 0) << res.output;
  EXPECT_NEAR(read_json(dir / "m.json")["stats"]["AP"].get<double>(),
              read_json(dir / "m2.json")["stats"]["AP"].get<double>(), 1e-3);

  // detect on one source image, with depth.
  const auto dataset = read_json(f / "split.json");
  const fs::path root = f / "people";
  const auto& image = dataset["images"][0];
  res =
      run_timclr("detect --model " + straight.string() + " --rgb " + (root / image["rgb"].get<std::string>()).string() +
                 " --depth " + (root / image["depth"].get<std::string>()).string() + " --score 0.0001 --out " +
                 (dir / "vis.png").string() + " --json " + (dir / "one.json").string());
  ASSERT_EQ(res.status, 0) << res.output;
  EXPECT_TRUE(fs::exists(dir / "vis.png"));
  EXPECT_TRUE(read_json(dir / "one.json").contains("detections"));
  // The export is a plain dict Python reads.
  res = run_timclr("finetune export " + straight.string() + " --out " + (dir / "det.pt").string());
  ASSERT_EQ(res.status, 0) << res.output;
  const auto exported = read_state_dict(dir / "det.pt");
  EXPECT_TRUE(exported.tensors.count("head.p3.3.weight"));
  EXPECT_EQ(exported.metadata["format"], "timclr-detector");
}

// A width-1/8 encoder fused (and pooling) at `fuse`, seeded, written as a timclr export.
void write_encoder_export(const fs::path& file, Block fuse, std::uint64_t seed) {
  torch::manual_seed(seed);
  RgbdEncoder encoder(EncoderConfig{0.125, fuse, fuse});
  StateDict exported;
  exported.tensors = named_state(*encoder);
  exported.metadata = {{"format", "timclr-encoder"}, {"width", 0.125}, {"fuse_at", block_name(fuse)}};
  write_state_dict(file, exported);
}

// The export through ONNX (scripts/export-onnx) and OpenCV DNN, with the decode, NMS and
// letterbox the export's metadata describes (tests/scripts/onnx_vs_detect.py), gives the boxes
// `timclr detect` gives on 8 real test images of the people set.
// --init without --width or --fuse-at takes them from the export's metadata, and says so; a
// flag given still wins (and then a mismatch is the shape error it was).
TEST(Finetune, InitTakesWidthAndFusionPointFromTheExport) {
  ScratchDir dir("finetune-init-width");
  write_encoder_export(dir / "encoder.pt", Block::c4, 5);
  auto res = run_timclr(
      tiny_finetune(dir / "run", {{"--max-steps", "1"}, {"--width", ""}, {"--init", (dir / "encoder.pt").string()}}) +
      " 2>&1");
  ASSERT_EQ(res.status, 0) << res.output;
  EXPECT_NE(res.output.find("--width 0.125 from " + (dir / "encoder.pt").string()), std::string::npos) << res.output;
  EXPECT_NE(res.output.find("--fuse-at c4 from"), std::string::npos) << res.output;
  const auto config = read_json(dir / "run" / "config.json");
  EXPECT_EQ(config["width"].get<double>(), 0.125);
  EXPECT_EQ(config["fuse-at"], "c4");
  res =
      run_timclr(tiny_finetune(dir / "run2",
                               {{"--max-steps", "1"}, {"--width", "0.25"}, {"--init", (dir / "encoder.pt").string()}}) +
                 " 2>&1");
  EXPECT_NE(res.status, 0);
  EXPECT_EQ(res.output.find("--width 0.125 from"), std::string::npos) << res.output;
}

// An encoder fused at c5 (whole ResNet-18 trunks) starts a detector at --fuse-at c5, which has no
// fusion unit: --init takes the trunks and says the joins start new; --init-fusion is refused.
TEST(Finetune, InitAtFuseC5TakesTheTrunksAndNoFusion) {
  ScratchDir dir("finetune-init-c5");
  write_encoder_export(dir / "encoder.pt", Block::c5, 6);
  auto res = run_timclr(tiny_finetune(dir / "run", {{"--max-steps", "1"}, {"--init", (dir / "encoder.pt").string()}}) +
                        " 2>&1");
  ASSERT_EQ(res.status, 0) << res.output;
  EXPECT_NE(res.output.find("init rgb from"), std::string::npos) << res.output;
  EXPECT_NE(res.output.find("init depth from"), std::string::npos) << res.output;
  EXPECT_NE(res.output.find("init fusion: nothing to take at --fuse-at c5"), std::string::npos) << res.output;
  EXPECT_EQ(read_json(dir / "run" / "config.json")["fuse-at"], "c5");
  res = run_timclr(
      tiny_finetune(dir / "run2",
                    {{"--max-steps", "1"}, {"--fuse-at", "c5"}, {"--init-fusion", (dir / "encoder.pt").string()}}) +
      " 2>&1");
  EXPECT_NE(res.status, 0);
  EXPECT_NE(res.output.find("no fusion unit to initialise"), std::string::npos) << res.output;
}

// --freeze encoder (the frozen probe) keeps every tensor the export gave, BN statistics included,
// gives them no optimiser state and trains the neck and heads; --freeze trunks lets the fusion
// conv and the fused C4 train; the run's config and export say what was frozen.
TEST(Finetune, FreezeKeepsTheEncoderAsLoadedAndTrainsTheRest) {
  ScratchDir dir("finetune-freeze");
  write_encoder_export(dir / "encoder.pt", Block::c3, 11);
  const auto exported = read_state_dict(dir / "encoder.pt").tensors;
  const auto train = [&](const std::string& name, const std::string& freeze) {
    const auto res = run_timclr(
        tiny_finetune(dir / name,
                      {{"--max-steps", "4"}, {"--init", (dir / "encoder.pt").string()}, {"--freeze", freeze}}) +
        " 2>&1");
    EXPECT_EQ(res.status, 0) << res.output;
    return res.output;
  };
  train("probe", "encoder");
  train("trunks", "trunks");
  train("full", "none");
  const auto model = [&](const std::string& name) { return test::checkpoint_model(dir / name / "checkpoint.pt"); };
  const auto optim = [&](const std::string& name) {
    return test::checkpoint_tensors(dir / name / "checkpoint.pt", "optim");
  };
  const auto has_state = [](const std::map<std::string, torch::Tensor>& o, const std::string& tensor) {
    for (const auto& [key, _] : o)
      if (key.size() > tensor.size() && key.compare(key.size() - tensor.size(), tensor.size(), tensor) == 0 &&
          key[key.size() - tensor.size() - 1] == '/')
        return true;
    return false;
  };
  const auto probe_model = model("probe"), trunks_model = model("trunks"), full_model = model("full");
  const auto probe_optim = optim("probe"), trunks_optim = optim("trunks");
  std::size_t compared = 0;
  for (const auto& [name, t] : exported) {
    if (name.rfind("rgbd.layer4.", 0) == 0) continue;  // the detector stops at C4
    const std::string m = "model." + name;
    ASSERT_TRUE(probe_model.count(m)) << m;
    // Weights and BN statistics as loaded, in the model and its EMA.
    EXPECT_TRUE(torch::equal(probe_model.at(m), t)) << m;
    EXPECT_TRUE(torch::equal(probe_model.at("ema." + name), t)) << name;
    EXPECT_FALSE(has_state(probe_optim, m)) << m;
    const bool trunk = name.rfind("rgb.", 0) == 0 || name.rfind("depth.", 0) == 0;
    if (trunk) {
      EXPECT_TRUE(torch::equal(trunks_model.at(m), t)) << m;
    }
    ++compared;
  }
  EXPECT_GT(compared, 50u);
  // What is not frozen trains: the neck and heads of the probe, the fusion conv under --freeze
  // trunks, everything of a full finetune.
  EXPECT_TRUE(has_state(probe_optim, "model.head.p3.0.0.weight") ||
              has_state(probe_optim, "model.neck.spp_pre.0.weight"));
  EXPECT_FALSE(torch::equal(trunks_model.at("model.fusion.conv.weight"), exported.at("fusion.conv.weight")));
  EXPECT_TRUE(has_state(trunks_optim, "model.fusion.conv.weight"));
  EXPECT_FALSE(torch::equal(full_model.at("model.rgb.conv1.weight"), exported.at("rgb.conv1.weight")));
  EXPECT_FALSE(torch::equal(full_model.at("model.rgb.bn1.running_mean"), exported.at("rgb.bn1.running_mean")));
  // Recorded: the config that reruns it, and the export.
  EXPECT_EQ(read_json(dir / "probe" / "config.json")["freeze"], "encoder");
  const auto res =
      run_timclr("finetune export " + (dir / "probe").string() + " --out " + (dir / "probe.pt").string() + " 2>&1");
  ASSERT_EQ(res.status, 0) << res.output;
  EXPECT_EQ(read_state_dict(dir / "probe.pt").metadata["training"]["freeze"], "encoder");
  // A bad value names the flag and the choices.
  const auto bad = run_timclr(tiny_finetune(dir / "bad", {{"--freeze", "heads"}}) + " 2>&1");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("--freeze"), std::string::npos) << bad.output;
}

TEST(OnnxExport, OpenCvDnnGivesTheBoxesOfDetect) {
  ScratchDir dir("onnx");
  auto res = run_timclr(tiny_finetune(dir / "run", {{"--max-steps", "40"}}));
  ASSERT_EQ(res.status, 0) << res.output;
  res = run_timclr("finetune export " + (dir / "run").string() + " --out " + (dir / "det.pt").string());
  ASSERT_EQ(res.status, 0) << res.output;
  const auto f = learn_detection_fixture();
  const auto dataset = read_json(f / "split.json");
  std::ofstream list(dir / "list.txt");
  int n = 0;
  for (const auto& image : dataset["images"]) {
    const auto tags = image.value("tags", nlohmann::json::array());
    if (n == 8 || std::find(tags.begin(), tags.end(), "split:test") == tags.end()) continue;
    list << (f / "people" / image["rgb"].get<std::string>()).string() << " "
         << (f / "people" / image["depth"].get<std::string>()).string() << "\n";
    ++n;
  }
  list.close();
  ASSERT_EQ(n, 8);
  const std::string score = "0.05";
  res = run_timclr("detect --model " + (dir / "run").string() + " --list " + (dir / "list.txt").string() + " --score " +
                   score + " --json " + (dir / "dt.json").string());
  ASSERT_EQ(res.status, 0) << res.output;
  res = run_command("/usr/bin/python3 " + std::string(TIMCLR_SOURCE_DIR) + "/tests/scripts/onnx_vs_detect.py " +
                    (dir / "det.pt").string() + " " + (dir / "list.txt").string() + " " + (dir / "dt.json").string() +
                    " " + score + " " + dir.path().string() + " 2>&1");
  EXPECT_EQ(res.status, 0) << res.output;
  std::cout << res.output;
  // The deploy API's backends in C++ (timclr detect --model FILE): OpenCV DNN on the ONNX graph,
  // libtorch on the export file and on its TorchScript graph; each against the run directory's
  // boxes.
  const auto expected = read_json(dir / "dt.json");
  res = run_command("/usr/bin/python3 " + std::string(TIMCLR_SOURCE_DIR) + "/scripts/export-torchscript " +
                    (dir / "det.pt").string() + " --out " + (dir / "det.torchscript").string() + " 2>&1");
  ASSERT_EQ(res.status, 0) << res.output;
  for (const auto* weights : {"detector.onnx", "det.pt", "det.torchscript"}) {
    const auto out = dir / (std::string(weights) + ".json");
    res = run_timclr("detect --model " + (dir / weights).string() + " --list " + (dir / "list.txt").string() +
                     " --score " + score + " --json " + out.string());
    ASSERT_EQ(res.status, 0) << res.output;
    const std::string file = weights;
    const std::string backend = file == "det.pt"            ? "torch backend"
                                : file == "det.torchscript" ? "torchscript ("
                                                            : "opencv backend";
    EXPECT_NE(res.output.find(backend), std::string::npos) << res.output;
    const auto got = read_json(out);
    ASSERT_EQ(got.size(), expected.size()) << weights;
    double worst_px = 0, worst_score = 0;
    for (const auto& e : expected) {
      double best = 1e9, best_score = 0;
      for (const auto& g : got) {
        if (g["image_id"] != e["image_id"] || g["category_id"] != e["category_id"]) continue;
        double d = 0;
        for (int k = 0; k < 4; ++k) d = std::max(d, std::abs(g["bbox"][k].get<double>() - e["bbox"][k].get<double>()));
        if (d < best) {
          best = d;
          best_score = std::abs(g["score"].get<double>() - e["score"].get<double>());
        }
      }
      worst_px = std::max(worst_px, best);
      worst_score = std::max(worst_score, best_score);
    }
    std::cout << weights << " through timclr detect: " << got.size() << " detections, largest |coordinate difference| "
              << worst_px << " px, |score difference| " << worst_score << "\n";
    EXPECT_LT(worst_px, 0.5) << weights;
    EXPECT_LT(worst_score, 1e-3) << weights;
  }
  // The schema document's Python example, on the .pt and on the .onnx.
  const auto first = f / "people" / dataset["images"][0]["rgb"].get<std::string>();
  const auto first_depth = f / "people" / dataset["images"][0]["depth"].get<std::string>();
  for (const auto* weights : {"det.pt", "detector.onnx"}) {
    res = run_command("/usr/bin/python3 " + std::string(TIMCLR_SOURCE_DIR) + "/tests/scripts/run_detector_example.py " +
                      (dir / weights).string() + " " + first.string() + " " + first_depth.string() + " " +
                      (dir / (std::string(weights) + ".png")).string() + " 2>&1");
    EXPECT_EQ(res.status, 0) << weights << ": " << res.output;
  }
}

// --threads 0 means one thread per core even where libtorch's own default (OpenMP's) is 1, as
// on a 2-core CI VM; a count given is taken as it is; bench detector says what it ran with.
TEST(LearnCli, ThreadsZeroIsOnePerCore) {
  const int before = torch::get_num_threads();
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (std::getenv("OMP_NUM_THREADS") == nullptr) {
    EXPECT_EQ(set_threads(0), cores);
  }
  EXPECT_EQ(set_threads(1), 1);
  torch::set_num_threads(before);
  if (std::getenv("OMP_NUM_THREADS") == nullptr) {
    const auto r = run_timclr("bench detector --size 32 --width 0.125 --batch 1 --iterations 1 --warmup 0");
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find(", " + std::to_string(cores) + " threads,"), std::string::npos) << r.output;
  }
}

// Flags the synopsis does not name join its first line (the main form), not the last one.
TEST(LearnCli, UsageAddsFlagsToTheMainFormNotToListLearners) {
  const auto help = run_timclr("pretrain --help").output;
  const auto start = help.find("usage: timclr pretrain --learner");
  ASSERT_NE(start, std::string::npos) << help;
  const auto first_end = help.find('\n', start);
  const std::string main_form = help.substr(start, first_end - start);
  const std::string second = help.substr(first_end + 1, help.find('\n', first_end + 1) - first_end - 1);
  EXPECT_NE(main_form.find("[--tau ARG]"), std::string::npos) << main_form;
  EXPECT_NE(second.find("--list-learners"), std::string::npos) << second;
  EXPECT_EQ(second.find("--tau"), std::string::npos) << second;
}

TEST(Finetune, BadInputIsAClearError) {
  ScratchDir dir("finetune-bad");
  const auto f = learn_detection_fixture();
  // A nominal batch larger than the epoch (36 training images, batches of 4: 9 batches, 16 to
  // a step) names --nominal-batch and images, not only --batch and pairs.
  {
    const auto r = run_timclr(tiny_finetune(dir / "r0", {{"--max-steps", "1"}, {"--nominal-batch", "64"}}));
    EXPECT_NE(r.status, 0);
    EXPECT_NE(r.output.find("lower --nominal-batch to at most 9 x --batch"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("or use more images"), std::string::npos) << r.output;
  }
  // A model directory from another learner.
  fs::create_directories(dir / "pre");
  write_json_atomic(dir / "pre" / "config.json", nlohmann::json{{"learner", "timclr"}});
  auto res = run_timclr("eval --model " + (dir / "pre").string() + " --data " + (f / "test").string());
  EXPECT_NE(res.status, 0);
  EXPECT_NE(res.output.find("not a MYOLOv4 detector"), std::string::npos) << res.output;
  // Not shards, a bad size, bad anchors.
  res = run_timclr(tiny_finetune(dir / "r1", {{"--max-steps", "1"}, {"--data", (f / "people").string()}}));
  EXPECT_NE(res.status, 0);
  EXPECT_NE(res.output.find("not a detection-shard folder"), std::string::npos) << res.output;
  res = run_timclr(tiny_finetune(dir / "r2", {{"--max-steps", "1"}, {"--size", "70"}}));
  EXPECT_NE(res.output.find("multiple of 16"), std::string::npos) << res.output;
  res = run_timclr(tiny_finetune(dir / "r3", {{"--max-steps", "1"}, {"--anchors", "1,2,3"}}));
  EXPECT_NE(res.output.find("expected 12 numbers"), std::string::npos) << res.output;
  // A depth image of the wrong size.
  const auto dataset = read_json(f / "split.json");
  const fs::path root = f / "people";
  ASSERT_EQ(run_timclr(tiny_finetune(dir / "ok", {{"--max-steps", "1"}})).status, 0);
  cv::imwrite((dir / "small.png").string(), cv::Mat(10, 12, CV_16UC1, cv::Scalar(1000)));
  res = run_timclr("detect --model " + (dir / "ok").string() + " --rgb " +
                   (root / dataset["images"][0]["rgb"].get<std::string>()).string() + " --depth " +
                   (dir / "small.png").string());
  EXPECT_NE(res.status, 0);
  EXPECT_NE(res.output.find("small.png: depth is 12x10 but the RGB image is 320x180"), std::string::npos) << res.output;
  // detect's NMS settings are ranged, NaN included.
  const std::string image = (root / dataset["images"][0]["rgb"].get<std::string>()).string();
  for (const std::string bad : {"--iou 2", "--iou nan", "--score nan", "--score -0.5", "--max-det -1"}) {
    res = run_timclr("detect --model " + (dir / "ok").string() + " --rgb " + image + " " + bad);
    EXPECT_EQ(res.status, 1) << bad << ": " << res.output;
    EXPECT_NE(res.output.find(bad.substr(0, bad.find(' '))), std::string::npos) << bad << ": " << res.output;
    EXPECT_NE(res.output.find("expected"), std::string::npos) << bad << ": " << res.output;
  }
  // An image whose header claims 20000 x 20000 pixels is refused before it is decoded (1.2 GB).
  {
    std::string png("\x89PNG\r\n\x1a\n", 8);
    const auto be32 = [](std::uint32_t v) {
      return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                         static_cast<char>(v)};
    };
    png += be32(13) + "IHDR" + be32(20000) + be32(20000) + std::string("\x08\x02\x00\x00\x00", 5) + be32(0);
    write_file_atomic(dir / "huge.png", png);
    res = run_timclr("detect --model " + (dir / "ok").string() + " --rgb " + (dir / "huge.png").string());
    EXPECT_EQ(res.status, 1) << res.output;
    EXPECT_NE(res.output.find("huge.png"), std::string::npos) << res.output;
    EXPECT_NE(res.output.find("20000"), std::string::npos) << res.output;
  }
  // --resume of a run directory whose config.json was deleted names that, not a missing flag.
  fs::create_directories(dir / "no-config");
  std::filesystem::copy_file(dir / "ok" / "checkpoint.pt", dir / "no-config" / "checkpoint.pt");
  res = run_timclr("finetune --out " + (dir / "no-config").string() + " --resume");
  EXPECT_EQ(res.status, 1) << res.output;
  EXPECT_NE(res.output.find("no config.json"), std::string::npos) << res.output;
  EXPECT_EQ(res.output.find("is required"), std::string::npos) << res.output;
  // --resume of a run directory without a checkpoint says so, instead of starting over at step 0.
  fs::create_directories(dir / "no-ckpt");
  std::filesystem::copy_file(dir / "ok" / "config.json", dir / "no-ckpt" / "config.json");
  res = run_timclr("finetune --out " + (dir / "no-ckpt").string() + " --resume");
  EXPECT_EQ(res.status, 1) << res.output;
  EXPECT_NE(res.output.find("has no checkpoint.pt"), std::string::npos) << res.output;
}

}  // namespace
}  // namespace timclr::learn
