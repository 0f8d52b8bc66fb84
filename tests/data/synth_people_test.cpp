// The hard people set: boxes from the rendered masks, recorded factors that match the pixels,
// light on RGB only, determinism, and factors carried through `labels import`.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "libdata/annotations/formats/importer.hpp"
#include "libdata/annotations/operations/operations.hpp"
#include "libdata/synth/people_synth.hpp"
#include "support/test_support.hpp"

namespace an = timclr::annotations;
namespace sy = timclr::synth;
namespace fs = std::filesystem;
using timclr::test::run_timclr;
using timclr::test::ScratchDir;

namespace {

sy::PeopleSynthOptions small(const fs::path& out, int images) {
  sy::PeopleSynthOptions o;
  o.out = out;
  o.images = images;
  o.seed = 7;
  o.width = 480;
  o.height = 270;
  o.threads = 2;
  return o;
}

double number(const an::Factors& f, const std::string& key) {
  auto it = f.find(key);
  if (it == f.end() || !std::holds_alternative<double>(it->second)) {
    ADD_FAILURE() << "no amount '" << key << "'";
    return -1;
  }
  return std::get<double>(it->second);
}

std::string text(const an::Factors& f, const std::string& key) {
  auto it = f.find(key);
  return it != f.end() && std::holds_alternative<std::string>(it->second) ? std::get<std::string>(it->second) : "";
}

cv::Mat mask_of(const an::Dataset& d, const an::Image& im) {
  cv::Mat m = cv::imread((d.root / "Masks" / fs::path(im.rgb).filename()).string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(m.type(), CV_16UC1) << im.rgb;
  return m;
}

const an::Annotation* box_of(const an::Dataset& d, int image_id, int instance) {
  for (const auto& a : d.annotations)
    if (a.image_id == image_id && number(a.factors, "instance") == instance) return &a;
  return nullptr;
}

std::string bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST(SynthPeople, BoxesAreTheBoundingBoxesOfTheVisibleMasks) {
  ScratchDir dir("people-boxes");
  auto o = small(dir.path(), 24);
  o.people = {2, 4};
  const an::Dataset d = sy::generate_people(o);
  ASSERT_GT(d.annotations.size(), 30u);
  for (const auto& a : d.annotations) {
    const an::Image& im = d.images[static_cast<std::size_t>(a.image_id - 1)];
    const cv::Mat mask = mask_of(d, im) == number(a.factors, "instance");
    const cv::Rect r = cv::boundingRect(mask);
    const cv::Rect2d box(a.x, a.y, a.w, a.h), m(r.x, r.y, r.width, r.height);
    const double iou = (box & m).area() / (box | m).area();
    EXPECT_GE(iou, 0.95) << im.rgb << " instance " << number(a.factors, "instance");
    EXPECT_EQ(cv::countNonZero(mask), number(a.factors, "visible_px")) << im.rgb;
    EXPECT_GE(number(a.factors, "visible"), o.min_visible_fraction);
  }
}

TEST(SynthPeople, PeopleBelowTheVisibleThresholdAreNotLabelled) {
  ScratchDir dir("people-threshold");
  auto o = small(dir.path(), 24);
  o.people = {3, 5};
  o.people_occlusion = 1;
  o.furniture_occlusion = 0.8;
  const an::Dataset d = sy::generate_people(o);
  std::size_t unlabelled_visible = 0;
  for (const auto& im : d.images) {
    const cv::Mat mask = mask_of(d, im);
    for (int id = 1; id <= static_cast<int>(number(im.factors, "people")); ++id) {
      const int visible = cv::countNonZero(mask == id);
      if (box_of(d, im.id, id)) continue;
      // Unlabelled: too few pixels, or too small a part of its silhouette (checked via the other test's factors).
      if (visible >= o.min_visible_px) ++unlabelled_visible;
    }
  }
  // Some people are visible but mostly hidden: the fraction threshold, not only the pixel count, decides.
  EXPECT_GT(unlabelled_visible, 0u);
  EXPECT_LT(d.annotations.size(), [&] {
    std::size_t n = 0;
    for (const auto& im : d.images) n += static_cast<std::size_t>(number(im.factors, "people"));
    return n;
  }());
}

TEST(SynthPeople, RecordedOccludedFractionsMatchTheRenderedMasks) {
  // The same people with and without what hides them: each factor has its own random stream.
  for (const std::string occluder : {"furniture", "people"}) {
    ScratchDir hidden_dir("people-occ"), clear_dir("people-clear");
    auto o = small(hidden_dir.path(), 16);
    o.people = {1, 1};
    o.truncation = o.mannequins = o.posters = 0;
    o.min_visible_fraction = 0;
    o.min_visible_px = 1;
    o.furniture_occlusion = occluder == "furniture" ? 1 : 0;
    o.people_occlusion = occluder == "people" ? 1 : 0;
    const an::Dataset hidden = sy::generate_people(o);
    o.out = clear_dir.path();
    o.furniture_occlusion = o.people_occlusion = 0;
    const an::Dataset clear = sy::generate_people(o);
    int occluded = 0;
    for (const auto& im : hidden.images) {
      const double visible_clear = cv::countNonZero(mask_of(clear, im) == 1);
      const double visible_hidden = cv::countNonZero(mask_of(hidden, im) == 1);
      ASSERT_GT(visible_clear, 0) << im.rgb;
      const double measured = 1 - visible_hidden / visible_clear;
      const an::Annotation* a = box_of(hidden, im.id, 1);
      if (!a) {
        EXPECT_EQ(visible_hidden, 0) << im.rgb;
        continue;
      }
      EXPECT_NEAR(number(a->factors, "occluded_" + occluder), measured, 0.02) << im.rgb;
      EXPECT_NEAR(number(box_of(clear, im.id, 1)->factors, "occluded_" + occluder), 0.0, 1e-9) << im.rgb;
      if (measured > 0.1) ++occluded;
    }
    EXPECT_GE(occluded, 4) << occluder << ": too few images actually hide the person";
  }
}

TEST(SynthPeople, LowLightIsDarkerAndNoisierByTheRecordedAmountsAndDepthIsUntouched) {
  ScratchDir normal_dir("people-normal"), dark_dir("people-dark");
  auto o = small(normal_dir.path(), 6);
  o.low_light = o.over_exposure = o.colour_cast = 0;
  const an::Dataset normal = sy::generate_people(o);
  o.out = dark_dir.path();
  o.low_light = 1;
  o.low_light_gain = {0.2, 0.3};  // bright enough that many pixels stay clear of clipping at 0
  o.low_light_noise = {4, 8};
  const an::Dataset dark = sy::generate_people(o);
  for (const auto& im : dark.images) {
    EXPECT_EQ(text(im.factors, "light"), "low");
    const double gain = number(im.factors, "light_gain"), sigma = number(im.factors, "noise_sigma");
    cv::Mat n, l;
    cv::imread((normal.root / im.rgb).string()).convertTo(n, CV_64F);
    cv::imread((dark.root / im.rgb).string()).convertTo(l, CV_64F);
    const cv::Scalar mean_n = cv::mean(n), mean_l = cv::mean(l);
    EXPECT_LT(mean_l[0] + mean_l[1] + mean_l[2], 0.5 * (mean_n[0] + mean_n[1] + mean_n[2])) << im.rgb;
    // Where neither clipping end is near: dark = gain * normal + N(0, sigma), rounded.
    const cv::Mat expected = n * gain;
    const cv::Mat usable = (expected > 3 * sigma) & (expected < 255 - 3 * sigma);
    const cv::Mat residual = l - expected;
    cv::Scalar mean, stddev;
    ASSERT_GT(cv::countNonZero(usable.reshape(1)), 10000) << im.rgb;
    cv::meanStdDev(residual.reshape(1), mean, stddev, usable.reshape(1));
    EXPECT_NEAR(mean[0], 0, 0.1 * sigma) << im.rgb;
    EXPECT_NEAR(stddev[0], std::sqrt(sigma * sigma + 1.0 / 12), 0.08 * sigma) << im.rgb;
    EXPECT_EQ(bytes(dark.root / im.depth), bytes(normal.root / im.depth)) << "light changed the depth of " << im.depth;
  }
}

TEST(SynthPeople, SameSeedWritesTheSameBytesOnAnyThreadCount) {
  ScratchDir a("people-a"), b("people-b");
  auto o = small(a.path(), 10);
  o.threads = 1;
  sy::generate_people(o);
  o.out = b.path();
  o.threads = 2;
  sy::generate_people(o);
  std::size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(a.path())) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a.path());
    EXPECT_EQ(bytes(e.path()), bytes(b.path() / rel)) << rel;
    ++files;
  }
  EXPECT_GT(files, 40u);
}

TEST(SynthPeople, ImportCarriesEveryFactorInEveryFormat) {
  for (const std::string format : {"ma", "iod", "voc", "yolo", "coco"}) {
    ScratchDir dir("people-import");
    auto o = small(dir.path(), 8);
    o.format = format;
    o.write_masks = false;
    const an::Dataset truth = sy::generate_people(o);
    an::ImportOptions io;
    io.root = dir.path();
    const an::ImportResult r = an::find_importer(format).run(io);
    ASSERT_EQ(r.dataset.images.size(), truth.images.size()) << format << r.report.summary();
    ASSERT_EQ(r.dataset.annotations.size(), truth.annotations.size()) << format;
    EXPECT_TRUE(r.report.warnings.empty()) << format << r.report.summary();
    for (std::size_t k = 0; k < truth.images.size(); ++k)
      EXPECT_EQ(r.dataset.images[k].factors, truth.images[k].factors) << format << " " << truth.images[k].rgb;
    for (const auto& a : r.dataset.annotations) {
      const an::Image& im = r.dataset.images[static_cast<std::size_t>(a.image_id - 1)];
      const an::Annotation* t = nullptr;
      for (const auto& b : truth.annotations)
        if (truth.images[static_cast<std::size_t>(b.image_id - 1)].rgb == im.rgb && std::abs(b.x - a.x) < 1 &&
            std::abs(b.y - a.y) < 1 && std::abs(b.w - a.w) < 1)
          t = &b;
      ASSERT_NE(t, nullptr) << format << " " << im.rgb;
      EXPECT_EQ(a.factors, t->factors) << format << " " << im.rgb;
    }
  }
}

TEST(SynthPeople, StatsSplitAndDrawUseTheFactors) {
  ScratchDir dir("people-cli");
  const std::string root = (dir / "set").string(), json = (dir / "set.json").string();
  ASSERT_EQ(run_timclr("synth people --out " + root + " --images 40 --size 320x180 --seed 3").status, 0);
  ASSERT_EQ(run_timclr("labels import --format ma --root " + root + " --out " + json).status, 0);
  const auto stats = run_timclr("labels stats " + json);
  ASSERT_EQ(stats.status, 0);
  EXPECT_NE(stats.output.find("factors per box:"), std::string::npos) << stats.output;
  EXPECT_NE(stats.output.find("  pose:"), std::string::npos) << stats.output;
  EXPECT_NE(stats.output.find("  light:"), std::string::npos) << stats.output;
  const std::string split = (dir / "split.json").string();
  const auto s = run_timclr("labels split " + json +
                            " --ratios train=0.5,test=0.5 --group-by none --stratify-by pose --out " + split);
  ASSERT_EQ(s.status, 0) << s.output;
  const auto split_stats = run_timclr("labels stats " + split);
  EXPECT_NE(split_stats.output.find("train:"), std::string::npos);
  const auto draw =
      run_timclr("labels draw " + split + " --images 16 --color-by pose --out " + (dir / "sheet.png").string());
  ASSERT_EQ(draw.status, 0) << draw.output;
  EXPECT_FALSE(cv::imread((dir / "sheet.png").string()).empty());
}

TEST(SynthPeople, SplitStratifiedByAFactorSpreadsItsRareCategoryOverTheSplits) {
  an::Dataset d;
  d.name = "strata";
  d.ensure_category("person");
  for (int k = 0; k < 40; ++k) {
    an::Image im;
    im.id = k + 1;
    im.rgb = "x" + std::to_string(k) + ".png";
    im.width = im.height = 100;
    d.images.push_back(im);
    an::Annotation a;
    a.id = k + 1;
    a.image_id = k + 1;
    a.category_id = 1;
    a.x = a.y = 1, a.w = a.h = 10;
    a.factors["pose"] = std::string(k % 10 == 0 ? "lying" : "standing");  // 4 lying boxes
    d.annotations.push_back(a);
  }
  for (std::uint64_t seed = 0; seed < 8; ++seed) {
    an::SplitOptions o;
    o.ratios = {{"train", 0.5}, {"test", 0.5}};
    o.by_group = false;
    o.stratify_factors = {"pose"};
    o.seed = seed;
    const an::Dataset s = an::split(d, o);
    int lying_train = 0;
    for (const auto& a : s.annotations)
      if (std::get<std::string>(a.factors.at("pose")) == "lying" &&
          s.images[static_cast<std::size_t>(a.image_id - 1)].tag_value("split") == "train")
        ++lying_train;
    EXPECT_EQ(lying_train, 2) << "seed " << seed;
  }
}

TEST(SynthPeople, DepthMissingIsTheShareOfEachPersonsPixelsWithoutAReading) {
  ScratchDir dir("people-depth");
  auto o = small(dir.path(), 12);
  o.depth_holes = o.range_limit = 1;
  const an::Dataset d = sy::generate_people(o);
  int some_missing = 0;
  for (const auto& a : d.annotations) {
    const an::Image& im = d.images[static_cast<std::size_t>(a.image_id - 1)];
    const cv::Mat mine = mask_of(d, im) == number(a.factors, "instance");
    const cv::Mat depth = cv::imread((d.root / im.depth).string(), cv::IMREAD_UNCHANGED);
    const double measured = cv::countNonZero(mine & (depth == 0)) / static_cast<double>(cv::countNonZero(mine));
    EXPECT_NEAR(number(a.factors, "depth_missing"), measured, 1e-9) << im.rgb;
    if (measured > 0.05) ++some_missing;
  }
  EXPECT_GT(some_missing, 0);
}
