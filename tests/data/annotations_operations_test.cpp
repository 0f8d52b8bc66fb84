// Relabel presets and maps, group-aware splits, merge, selection.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>

#include "libdata/annotations/operations/operations.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "support/test_support.hpp"

namespace an = timclr::annotations;

namespace {

// `groups` sequences of `per_group` frames, each frame with one box of class (frame % classes).
an::Dataset synthetic(int groups, int per_group, int classes = 2) {
  an::Dataset d;
  d.name = "synthetic";
  d.root = "/data";
  for (int c = 0; c < classes; ++c) d.ensure_category("class" + std::to_string(c));
  for (int g = 0; g < groups; ++g)
    for (int f = 0; f < per_group; ++f) {
      an::Image im;
      im.id = static_cast<int>(d.images.size()) + 1;
      im.rgb = "g" + std::to_string(g) + "/" + std::to_string(f) + ".png";
      im.width = 100, im.height = 100;
      im.group = "g" + std::to_string(g);
      d.images.push_back(im);
      an::Annotation a;
      a.id = im.id, a.image_id = im.id, a.category_id = 1 + (im.id % classes);
      a.x = 1, a.y = 1, a.w = 10, a.h = 10;
      d.annotations.push_back(a);
    }
  return d;
}

an::Dataset ma_classes() {
  an::Dataset d = synthetic(1, 6, 1);
  d.categories.clear();
  const char* names[] = {"person", "crutches", "walking_frame", "wheelchair", "push_wheelchair"};
  for (const char* n : names) d.ensure_category(n);
  for (std::size_t k = 0; k < d.annotations.size(); ++k) d.annotations[k].category_id = 1 + static_cast<int>(k % 5);
  return d;
}

an::SplitOptions ratios(double train, std::uint64_t seed, bool by_group = true) {
  an::SplitOptions o;
  o.ratios = {{"train", train}, {"test", 1 - train}};
  o.seed = seed;
  o.by_group = by_group;
  return o;
}

}  // namespace

TEST(AnnotationsRelabel, MaPersonPresetGivesOnePersonClass) {
  const an::Dataset r = an::relabel(ma_classes(), an::class_map_preset("ma-person"));
  ASSERT_EQ(r.categories.size(), 1u);
  EXPECT_EQ(r.categories[0].name, "person");
  EXPECT_EQ(r.categories[0].id, 1);
  EXPECT_EQ(r.annotations.size(), 6u);
  for (const auto& a : r.annotations) EXPECT_EQ(a.category_id, 1);
}

TEST(AnnotationsRelabel, UsarPresetKeepsTheSixBodyParts) {
  an::Dataset d = synthetic(1, 6, 6);
  const char* parts[] = {"arm", "foot", "hand", "head", "leg", "torso"};
  for (int k = 0; k < 6; ++k) d.categories[static_cast<std::size_t>(k)].name = parts[k];
  const an::Dataset r = an::relabel(d, an::class_map_preset("usar-body-parts"));
  ASSERT_EQ(r.categories.size(), 6u);
  std::set<std::string> names;
  for (const auto& c : r.categories) {
    names.insert(c.name);
    EXPECT_EQ(c.supercategory, "body-part");
  }
  EXPECT_EQ(names, (std::set<std::string>{"arm", "foot", "hand", "head", "leg", "torso"}));
}

TEST(AnnotationsRelabel, ClassWithoutAMapEntryIsAnError) {
  an::ClassMap m;
  m.entries["person"] = "person";
  try {
    an::relabel(ma_classes(), m);
    FAIL() << "no error";
  } catch (const timclr::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("class 'crutches' has no entry"), std::string::npos) << e.what();
  }
}

TEST(AnnotationsRelabel, NullDropsBoxesAndRenameRenames) {
  timclr::test::ScratchDir dir("ann-ops");
  timclr::write_file_atomic(dir / "map.json", R"({"map": {"class0": "walker", "class1": null}})");
  const an::Dataset r = an::relabel(synthetic(2, 4), an::read_class_map(dir / "map.json"));
  ASSERT_EQ(r.categories.size(), 1u);
  EXPECT_EQ(r.categories[0].name, "walker");
  EXPECT_EQ(r.annotations.size(), 4u);
  EXPECT_EQ(r.images.size(), 8u);  // images stay, only boxes are dropped
}

TEST(AnnotationsSplit, SameSeedSameSplit) {
  const an::Dataset d = synthetic(40, 5);
  EXPECT_EQ(an::to_json(an::split(d, ratios(0.65, 7))), an::to_json(an::split(d, ratios(0.65, 7))));
  EXPECT_NE(an::to_json(an::split(d, ratios(0.65, 7))), an::to_json(an::split(d, ratios(0.65, 8))));
}

TEST(AnnotationsSplit, GroupsNeverStraddleSplits) {
  const an::Dataset s = an::split(synthetic(37, 7), ratios(0.8, 3));
  std::map<std::string, std::set<std::string>> splits_of_group;
  for (const auto& im : s.images) splits_of_group[im.group].insert(im.tag_value("split"));
  for (const auto& [g, splits] : splits_of_group) EXPECT_EQ(splits.size(), 1u) << g;
}

TEST(AnnotationsSplit, SizesAreCloseToTheRatios) {
  const an::Dataset s = an::split(synthetic(100, 5), ratios(0.65, 1));
  const auto c = an::count_splits(s);
  EXPECT_NEAR(c.images.at("train") / 500.0, 0.65, 0.02);
  EXPECT_NEAR(c.images.at("test") / 500.0, 0.35, 0.02);
}

TEST(AnnotationsSplit, StratifiedSplitBalancesARareClass) {
  an::Dataset d = synthetic(60, 1, 1);
  const int rare = d.ensure_category("rare");
  for (std::size_t k = 0; k < 10; ++k) d.annotations[k * 6].category_id = rare;
  auto o = ratios(0.8, 2, false);
  o.stratify = true;
  const auto c = an::count_splits(an::split(d, o));
  EXPECT_EQ(c.boxes.at("train").at("rare"), 8u);
  EXPECT_EQ(c.boxes.at("test").at("rare"), 2u);
}

TEST(AnnotationsSplit, RatiosMustSumToOne) {
  an::SplitOptions o;
  o.ratios = an::parse_ratios("train=0.5,test=0.4");
  EXPECT_THROW(an::split(synthetic(3, 1), o), timclr::DataError);
  EXPECT_THROW(an::parse_ratios("train:0.5"), timclr::DataError);
}

TEST(AnnotationsSplit, ResplittingReplacesTheOldSplitTag) {
  const an::Dataset once = an::split(synthetic(10, 2), ratios(0.5, 1));
  const an::Dataset twice = an::split(once, ratios(0.5, 2));
  for (const auto& im : twice.images) {
    std::size_t n = 0;
    for (const auto& t : im.tags) n += t.rfind("split:", 0) == 0;
    EXPECT_EQ(n, 1u);
  }
}

TEST(AnnotationsMerge, UnifiesCategoriesByNameAndRenumbers) {
  an::Dataset a = synthetic(2, 2), b = synthetic(1, 3);
  b.name = "other";
  b.root = "/data/other";
  std::swap(b.categories[0].name, b.categories[1].name);
  const an::Dataset m = an::merge({a, b}, "both");
  EXPECT_EQ(m.categories.size(), 2u);
  EXPECT_EQ(m.images.size(), 7u);
  EXPECT_EQ(m.root, "/data");
  EXPECT_EQ(m.images[4].rgb, "other/g0/0.png");
  EXPECT_NO_THROW(an::validate(m));
  // b's first box was class1 under b's swapped names: it must still be called class1.
  EXPECT_EQ(m.category(m.annotations[4].category_id)->name, b.category(b.annotations[0].category_id)->name);
}

TEST(AnnotationsSelect, PicksATestSetWithItsBoxes) {
  an::Dataset d = synthetic(3, 2);
  d.images[1].tags = {"testset:TS2"};
  const an::Dataset s = an::select(d, "", "TS2");
  ASSERT_EQ(s.images.size(), 1u);
  ASSERT_EQ(s.annotations.size(), 1u);
  EXPECT_EQ(s.annotations[0].image_id, d.images[1].id);
  EXPECT_THROW(an::select(d, "train", ""), timclr::DataError);
}
