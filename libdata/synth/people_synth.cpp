#include "libdata/synth/people_synth.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libdata/annotations/figure.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/progress_sink.hpp"
#include "libdata/core/random.hpp"
#include "libdata/synth/detection_common.hpp"
#include "libdata/synth/ntu_synth.hpp"
#include "libdata/synth/people_formats.hpp"
#include "libdata/synth/people_world.hpp"

namespace timclr::synth {

namespace an = annotations;
namespace fs = std::filesystem;

const std::vector<std::string>& people_formats() {
  static const std::vector<std::string> names = {"ma", "iod", "voc", "yolo", "coco"};
  return names;
}

Range parse_range(const std::string& text, const std::string& flag) {
  double a = 0, b = 0;
  char tail = 0;
  const int n = std::sscanf(text.c_str(), "%lf-%lf%c", &a, &b, &tail);
  if (n == 1) return {a, a};
  if (n != 2 || b < a) fail(flag + ": '" + text + "' is not a range A-B with A <= B (e.g. 0.1-0.3)");
  return {a, b};
}

std::vector<double> parse_pose_weights(const std::string& text, std::vector<double> weights) {
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    const std::size_t eq = item.find('=');
    const auto& names = pose_names();
    const auto it = std::find(names.begin(), names.end(), item.substr(0, eq));
    char* end = nullptr;
    const double w = eq == std::string::npos ? -1 : std::strtod(item.c_str() + eq + 1, &end);
    if (it == names.end() || !end || *end || w < 0)
      fail("--poses: '" + item + "' is not pose=weight (poses: standing walking sitting bending crouching lying)");
    weights[static_cast<std::size_t>(it - names.begin())] = w;
    start = comma + 1;
  }
  return weights;
}

namespace {

constexpr int kRooms = 8;

struct Room {
  PeopleCamera camera;
  cv::Mat rgb, depth;
};

// The rooms of `synth ntu` (setups 1-4, cameras 1-2, their depth->colour maps), with the camera
// height chosen so that the floor meets the back wall where the painted room has its horizon.
std::vector<Room> make_rooms(const PeopleSynthOptions& o) {
  std::vector<Room> rooms;
  const cv::Size size(o.width, o.height);
  for (int k = 0; k < kRooms; ++k) {
    const int setup = 1 + k % 4, camera = 1 + k / 4;
    KeyedRandom r(hash_keys(o.seed, 0x7e0, static_cast<std::uint64_t>(k)));
    const double wall = r.uniform(5.5, 8.0);
    const cv::Matx23d map = synth_depth_to_color(setup, camera, o.seed);
    const PeopleCamera probe(map, size, 1.0, wall);
    const double ray = probe.ray_y(o.height * 0.6);
    PeopleCamera cam(map, size, ray < -0.02 ? -ray * wall : 0.8, wall);
    cv::Mat depth = cam.room_depth();
    rooms.push_back({cam,
                     room_background(size, hash_keys(o.seed, static_cast<std::uint64_t>(setup),
                                                     static_cast<std::uint64_t>(camera))),
                     depth});
  }
  return rooms;
}

struct PersonStats {
  std::int64_t visible = 0;
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
};

std::string occlusion_level(double hidden) { return hidden < 0.05 ? "none" : hidden < 0.5 ? "partial" : "heavy"; }

struct ImageResult {
  an::Image image;
  std::vector<an::Annotation> boxes;
};

void write_png(const fs::path& path, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  // Fast settings: PNG encoding is most of the generation time, and run-length matching suits
  // the flat synthetic images (smaller and a third faster than the default strategy).
  if (!cv::imencode(".png", image, bytes,
                    {cv::IMWRITE_PNG_COMPRESSION, 1, cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_RLE}))
    fail({path.string()}, "PNG encoding failed");
  detection_detail::write_text(path, std::string(bytes.begin(), bytes.end()));
}

// Boxes and box factors of the people in `scene`.
std::vector<an::Annotation> people_boxes(const PeopleSynthOptions& o, const WorldPlan& w, const PeopleCamera& cam,
                                         const RenderedScene& scene, bool person_only) {
  std::vector<PersonStats> stats(w.people.size() + 1);
  for (int y = 0; y < scene.mask.rows; ++y) {
    const auto* row = scene.mask.ptr<std::uint16_t>(y);
    for (int x = 0; x < scene.mask.cols; ++x) {
      const int id = row[x];
      if (id < 1 || id > static_cast<int>(w.people.size())) continue;
      PersonStats& s = stats[static_cast<std::size_t>(id)];
      ++s.visible;
      s.x0 = std::min(s.x0, x), s.y0 = std::min(s.y0, y), s.x1 = std::max(s.x1, x), s.y1 = std::max(s.y1, y);
    }
  }
  std::vector<an::Annotation> boxes;
  for (const PersonPlan& p : w.people) {
    const PersonStats& s = stats[static_cast<std::size_t>(p.instance)];
    const Silhouette sil = silhouette(cam, w.primitives, p.instance);
    std::int64_t by_furniture = 0, by_people = 0;
    for (int y = 0; y < sil.inside.rows; ++y) {
      const auto* in = sil.inside.ptr<std::uint8_t>(y);
      const auto* m = scene.mask.ptr<std::uint16_t>(y + sil.roi.y) + sil.roi.x;
      for (int x = 0; x < sil.inside.cols; ++x) {
        if (!in[x] || m[x] == p.instance) continue;
        if (m[x] >= kFurnitureId)
          ++by_furniture;
        else if (m[x] > 0)
          ++by_people;
      }
    }
    const double full = std::max<std::int64_t>(1, sil.full), in_frame = std::max<std::int64_t>(1, sil.in_frame);
    if (s.visible < o.min_visible_px || s.visible < o.min_visible_fraction * full) continue;
    an::Annotation a;
    static const int kCategoryOfAid[] = {1, 3, 2, 4, 5};  // MA's ids: person crutches walking_frame wheelchair push_
    a.category_id = person_only ? 1 : kCategoryOfAid[p.aid];
    a.x = s.x0, a.y = s.y0, a.w = s.x1 - s.x0 + 1, a.h = s.y1 - s.y0 + 1;
    a.depth_m = std::round(p.distance_m * 1000) / 1000;
    const double truncated = 1 - sil.in_frame / full, hidden = 1 - s.visible / in_frame;
    a.factors = {{"pose", pose_name(p.pose)},
                 {"aid", std::string(kAidNames[p.aid])},
                 {"visible", s.visible / full},
                 {"visible_px", static_cast<double>(s.visible)},
                 {"full_px", static_cast<double>(sil.full)},
                 {"occluded_furniture", by_furniture / in_frame},
                 {"occluded_people", by_people / in_frame},
                 {"occlusion", occlusion_level(hidden)},
                 {"truncated", truncated},
                 {"truncation", std::string(truncated > 0.02 ? "yes" : "no")},
                 {"distance_m", *a.depth_m},
                 {"instance", static_cast<double>(p.instance)},
                 {"occluder", std::string(p.occluder ? "yes" : "no")}};
    boxes.push_back(std::move(a));
  }
  return boxes;
}

ImageResult make_image(const PeopleSynthOptions& o, const people_detail::PeopleLayout& layout,
                       const std::vector<Room>& rooms, int index) {
  const Room& room = rooms[static_cast<std::size_t>(index % kRooms)];
  const std::uint64_t key = hash_keys(o.seed, 0x9e091e, static_cast<std::uint64_t>(index));
  WorldPlan w = plan_world(o, room.camera, key);
  RenderedScene scene = render_people_scene(room.camera, room.rgb, room.depth, w.primitives);
  ImageResult r;
  r.boxes = people_boxes(o, w, room.camera, scene, layout.format == "iod");
  apply_light(scene.rgb, w.light, hash_keys(key, 0x11647));
  apply_depth_defects(scene.depth, w.depth, hash_keys(key, 0xde9));
  for (auto& a : r.boxes) {  // what the depth defects took from each person
    const cv::Rect box(static_cast<int>(a.x), static_cast<int>(a.y), static_cast<int>(a.w), static_cast<int>(a.h));
    const auto id = static_cast<int>(std::get<double>(a.factors.at("instance")));
    const cv::Mat mine = scene.mask(box) == id;
    const double missing = cv::countNonZero(mine & (scene.depth(box) == 0));
    a.factors["depth_missing"] = missing / std::max(1, cv::countNonZero(mine));
  }
  char stem[64];
  std::snprintf(stem, sizeof stem, "people_s%03d_%06d", index / 50, index);
  an::Image& im = r.image;
  im.rgb = layout.rgb_dir + stem + ".png";
  im.depth = layout.depth_dir + stem + ".png";
  if (!layout.jet_dir.empty()) im.depth_jet = layout.jet_dir + stem + ".png";
  im.width = o.width;
  im.height = o.height;
  im.group = std::string(stem).substr(0, 11);
  const LightEffect& l = w.light;
  const DepthDefects& d = w.depth;
  im.factors = {{"light", l.condition},
                {"light_gain", l.gain},
                {"noise_sigma", l.noise_sigma},
                {"cast", l.cast},
                {"cast_strength", l.cast_strength},
                {"people", static_cast<double>(w.people.size())},
                {"labelled", static_cast<double>(r.boxes.size())},
                {"mannequins", static_cast<double>(w.mannequins)},
                {"posters", static_cast<double>(w.posters)},
                {"depth_defects", d.summary()},
                {"depth_holes", d.hole_fraction},
                {"flying_pixels", d.flying_fraction},
                {"out_of_range", d.out_of_range_fraction},
                {"range_max_m", d.range ? std::round(d.range_max_m * 1000) / 1000 : 0.0},
                {"room", static_cast<double>(index % kRooms)}};
  cv::Mat bgr;
  cv::cvtColor(scene.rgb, bgr, cv::COLOR_RGB2BGR);
  write_png(o.out / im.rgb, bgr);
  write_png(o.out / im.depth, scene.depth);
  if (!im.depth_jet.empty()) write_png(o.out / im.depth_jet, an::depth_jet(scene.depth));
  if (o.write_masks) write_png(o.out / "Masks" / (std::string(stem) + ".png"), scene.mask);
  return r;
}

void check_options(const PeopleSynthOptions& o) {
  if (o.out.empty()) fail("synth people: --out is required");
  if (o.images < 1) fail("synth people: --images must be at least 1");
  if (o.width < 64 || o.height < 64) fail("synth people: --size must be at least 64x64");
  if (o.people.first < 0 || o.people.second > 12) fail("synth people: --people must lie in 0-12");
  for (auto [v, name] : {std::pair{o.furniture_occlusion, "--furniture-occlusion"},
                         {o.people_occlusion, "--people-occlusion"},
                         {o.truncation, "--truncation"},
                         {o.aids, "--aids"},
                         {o.low_light, "--low-light"},
                         {o.over_exposure, "--over-exposure"},
                         {o.colour_cast, "--colour-cast"},
                         {o.mannequins, "--mannequins"},
                         {o.posters, "--posters"},
                         {o.depth_holes, "--depth-holes"},
                         {o.flying_pixels, "--flying-pixels"},
                         {o.range_limit, "--range-limit"},
                         {o.quantisation, "--quantisation"},
                         {o.min_visible_fraction, "--min-visible"}})
    if (!(v >= 0 && v <= 1)) fail(std::string("synth people: ") + name + " must be a rate in [0, 1]");
  if (o.low_light + o.over_exposure + o.colour_cast > 1 + 1e-9)
    fail("synth people: --low-light + --over-exposure + --colour-cast must not exceed 1 (they exclude each other)");
  double total = 0;
  for (double w : o.pose_weights) total += w;
  if (o.pose_weights.size() != pose_names().size() || !(total > 0)) fail("synth people: --poses needs a weight > 0");
}

}  // namespace

an::Dataset generate_people(const PeopleSynthOptions& o) {
  check_options(o);
  const auto& layout = people_detail::people_layout(o.format);
  const std::vector<Room> rooms = make_rooms(o);
  std::vector<ImageResult> results(static_cast<std::size_t>(o.images));
  ProgressReport progress(o.progress, "synth people", results.size(), "images");
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(0, o.images, [&](int i) {
      results[static_cast<std::size_t>(i)] = make_image(o, layout, rooms, i);
      progress.advance();
    });
  });
  progress.finish();
  an::Dataset truth;
  truth.name = "people";
  truth.root = o.out;
  if (layout.format == "iod")
    truth.ensure_category("person");
  else
    for (const char* c : {"person", "crutches", "walking_frame", "wheelchair", "push_wheelchair"})
      truth.ensure_category(c);
  for (auto& r : results) {
    truth.add_image(std::move(r.image), std::move(r.boxes));
  }
  people_detail::write_people_annotations(layout, truth);
  return truth;
}

}  // namespace timclr::synth
