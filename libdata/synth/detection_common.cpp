#include "libdata/synth/detection_common.hpp"

#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/synth/detection_synth.hpp"

namespace timclr::synth {

using namespace annotations;  // NOLINT: the generators write and return annotations' records

const std::vector<DetectionSynthesizer>& detection_synthesizers() {
  static const std::vector<DetectionSynthesizer> table = {
      {"ma", synth_ma}, {"iod", synth_iod}, {"voc", synth_voc}, {"yolo", synth_yolo}, {"coco", synth_coco},
  };
  return table;
}

namespace detection_detail {

void write_text(const fs::path& path, const std::string& contents) {
  fs::create_directories(path.parent_path());
  const fs::path temp = partial_path(path);
  {
    std::ofstream out(temp, std::ios::binary);
    out << contents;
    if (!out.flush()) fail({path.string()}, "write failed (disk full?)");
  }
  fs::rename(temp, path);
}

void write_png(const fs::path& path, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) fail({path.string()}, "PNG encoding failed");
  write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
}

void write_image_sets(const fs::path& dir, const std::map<std::string, std::vector<std::string>>& lists) {
  for (const auto& [name, stems] : lists) {
    std::string text;
    for (const auto& s : stems) text += s + "\n";
    write_text(dir / (name + ".txt"), text);
  }
}

const std::vector<std::string>& usar_classes() {
  static const std::vector<std::string> names = {"arm", "foot", "hand", "head", "leg", "torso"};
  return names;
}

Dataset usar_truth(const std::string& format, const fs::path& root) {
  Dataset truth;
  truth.name = format;
  truth.root = root;
  for (const auto& c : usar_classes()) truth.ensure_category(c);
  return truth;
}

std::vector<UsarFrame> plan_usar(int images) {
  // Six recording sessions: three for training, then TS1 (fully visible), TS2 (occlusion and
  // deformation), TS3 (low light), as in the USAR paper's test sets.
  static const char* testsets[] = {"", "", "", "TS1", "TS2", "TS3"};
  std::vector<UsarFrame> plan;
  for (int i = 0; i < images; ++i) {
    const int g = i * 6 / std::max(1, images);
    char stem[64];
    std::snprintf(stem, sizeof stem, "usar_s%d_%04d", g, i);
    plan.push_back({stem, "usar_s" + std::to_string(g), testsets[g], i % 6 == 5 ? 0 : 1 + i % 2});
  }
  return plan;
}

std::map<std::string, std::vector<std::string>> usar_lists(const std::vector<UsarFrame>& plan) {
  std::map<std::string, std::vector<std::string>> lists = {{"TS1", {}}, {"TS2", {}}, {"TS3", {}}};
  for (const auto& f : plan)
    if (!f.testset.empty()) lists[f.testset].push_back(f.stem);
  return lists;
}

int add_usar_frame(Dataset& truth, const UsarFrame& frame, const std::string& rgb, const std::string& depth,
                   SplitMix64& rng, bool write, const std::string& source_file, Scene* scene_out) {
  const cv::Size size(kUsarWidth, kUsarHeight);
  Scene scene = write ? render_scene(size, frame.figures, rng, frame.testset == "TS3")
                      : Scene{{}, {}, layout_figures(size, frame.figures, rng)};
  if (write) {
    write_png(truth.root / rgb, scene.rgb);
    write_png(truth.root / depth, scene.depth);
  }
  Image image;
  image.rgb = rgb;
  image.depth = depth;
  image.width = kUsarWidth;
  image.height = kUsarHeight;
  image.group = frame.group;
  if (!frame.testset.empty()) image.tags.push_back("testset:" + frame.testset);
  std::vector<Annotation> boxes;
  for (const auto& f : scene.figures)
    for (const auto& p : f.parts) {
      Annotation a;
      a.category_id = truth.ensure_category(p.name);
      a.x = p.box.x, a.y = p.box.y, a.w = p.box.width, a.h = p.box.height;
      a.source_file = source_file;
      boxes.push_back(a);
    }
  if (scene_out) *scene_out = std::move(scene);
  return truth.add_image(std::move(image), std::move(boxes));  // ids are sequential in fixtures
}

nlohmann::json coco_image(int id, const std::string& file_name, int width, int height) {
  return {{"id", id}, {"file_name", file_name}, {"depth_file", file_name}, {"width", width}, {"height", height}};
}

nlohmann::json coco_annotation(const Annotation& a) {
  return {{"id", a.id},
          {"image_id", a.image_id},
          {"category_id", a.category_id},
          {"bbox", {a.x, a.y, a.w, a.h}},
          {"area", a.w * a.h},
          {"iscrowd", 0}};
}

void write_coco(const fs::path& file, const std::string& description, const nlohmann::json& images,
                const nlohmann::json& annotations, const nlohmann::json& categories) {
  write_json_atomic(file, {{"info", {{"description", description}}},
                           {"images", images},
                           {"annotations", annotations},
                           {"categories", categories}});
}

}  // namespace detection_detail
}  // namespace timclr::synth
