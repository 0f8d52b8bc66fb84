#include "libdata/shards/detection_shard_writer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <unordered_map>

#include "libdata/annotations/operations/operations.hpp"
#include "libdata/augment/letterbox.hpp"
#include "libdata/core/directory_lock.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/image_header.hpp"
#include "libdata/core/json_fields.hpp"
#include "libdata/core/random.hpp"
#include "libdata/core/write_env.hpp"
#include "libdata/shards/h5.hpp"

namespace timclr::shards {

using annotations::Annotation;
using annotations::Dataset;
using annotations::Image;
using annotations::SkippedFile;

namespace {

struct ShardBuffers {
  std::vector<double> letterbox;
  std::vector<std::int32_t> source, box_count, box_category;
  std::vector<std::int64_t> box_start;
  std::vector<float> boxes;
  std::vector<std::uint8_t> box_crowd;
  std::vector<double> box_area;
};

template <typename T>
void write_table(const h5::Handle& file, const char* name, hid_t file_type, hid_t memory_type,
                 const std::vector<T>& values, hsize_t columns) {
  const hsize_t rows = values.size() / columns;
  std::vector<hsize_t> dims = {rows};
  if (columns > 1) dims.push_back(columns);
  const h5::Handle d = h5::create_dataset(file, name, file_type, dims);
  if (rows > 0) h5::write_rows(d, memory_type, 0, rows, values.data());
}

class ShardWriter {
 public:
  ShardWriter(const fs::path& target, const Dataset& d, const DetectionShardOptions& o)
      : target_(target), partial_(partial_path(target)), size_(static_cast<hsize_t>(o.size)) {
    file_ = h5::create_file(partial_);
    h5::DatasetOptions image_options;
    image_options.chunk = {1, size_, size_, 3};
    image_options.extendable = true;
    image_options.deflate = o.deflate;
    rgb_ = h5::create_dataset(file_, "rgb", H5T_STD_U8LE, {0, size_, size_, 3}, image_options);
    image_options.chunk = {1, size_, size_};
    depth_ = h5::create_dataset(file_, "depth", H5T_STD_U16LE, {0, size_, size_}, image_options);
    h5::set_attribute(file_, "format_version", kDetectionShardWriteVersion);
    h5::set_attribute(file_, "size", static_cast<std::int64_t>(o.size));
    h5::set_attribute(file_, "dataset", d.name);
    h5::set_attribute(file_, "split", o.split);
  }
  ~ShardWriter() {
    if (!done_) {
      file_ = {};
      std::error_code ec;
      fs::remove(partial_, ec);
    }
  }

  void add(const cv::Mat& rgb, const cv::Mat& depth, const augment::Letterbox& l, const Image& im,
           const std::vector<const Annotation*>& boxes) {
    h5::set_rows(rgb_, rows_ + 1);
    h5::set_rows(depth_, rows_ + 1);
    h5::write_rows(rgb_, H5T_NATIVE_UINT8, rows_, 1, rgb.data);
    h5::write_rows(depth_, H5T_NATIVE_UINT16, rows_, 1, depth.data);
    ++rows_;
    b_.letterbox.insert(b_.letterbox.end(), {l.scale, l.pad_x, l.pad_y});
    b_.source.insert(b_.source.end(), {im.id, im.width, im.height});
    b_.box_start.push_back(static_cast<std::int64_t>(b_.box_category.size()));
    b_.box_count.push_back(static_cast<std::int32_t>(boxes.size()));
    for (const Annotation* a : boxes) {
      b_.boxes.insert(b_.boxes.end(),
                      {static_cast<float>(a->x * l.scale + l.pad_x), static_cast<float>(a->y * l.scale + l.pad_y),
                       static_cast<float>(a->w * l.scale), static_cast<float>(a->h * l.scale)});
      b_.box_category.push_back(a->category_id);
      b_.box_crowd.push_back(a->iscrowd != 0 ? 1 : 0);
      b_.box_area.push_back(a->area.value_or(a->w * a->h));
    }
  }
  std::size_t images() const { return static_cast<std::size_t>(rows_); }
  std::size_t boxes() const { return b_.box_category.size(); }

  // Writes the tables, closes, renames into place; returns the digest of the finished file.
  std::string finish() {
    write_table(file_, "letterbox", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, b_.letterbox, 3);
    write_table(file_, "source", H5T_STD_I32LE, H5T_NATIVE_INT32, b_.source, 3);
    write_table(file_, "box_start", H5T_STD_I64LE, H5T_NATIVE_INT64, b_.box_start, 1);
    write_table(file_, "box_count", H5T_STD_I32LE, H5T_NATIVE_INT32, b_.box_count, 1);
    write_table(file_, "boxes", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, b_.boxes, 4);
    write_table(file_, "box_category", H5T_STD_I32LE, H5T_NATIVE_INT32, b_.box_category, 1);
    write_table(file_, "box_crowd", H5T_STD_U8LE, H5T_NATIVE_UINT8, b_.box_crowd, 1);
    write_table(file_, "box_area", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, b_.box_area, 1);
    rgb_.close();
    depth_.close();
    file_.close();
    commit_file(partial_, target_);
    done_ = true;
    return file_digest(target_);
  }

 private:
  fs::path target_, partial_;
  hsize_t size_, rows_ = 0;
  h5::Handle file_, rgb_, depth_;
  ShardBuffers b_;
  bool done_ = false;
};

void remove_previous_output(const fs::path& out) {
  const fs::path manifest = out / "manifest.json";
  if (fs::exists(manifest)) {
    bool ours = false;
    try {
      const auto j = read_json(manifest);
      ours = tag_is(j, "kind", "detection-shards");
    } catch (const DataError&) {
    }
    if (!ours) fail({manifest.string()}, "is not a detection-shard manifest: choose another --out");
  }
  fs::remove(manifest);
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    const bool partial = name.find(".partial-") != std::string::npos;
    if (name.rfind("det-", 0) == 0 && (e.path().extension() == ".h5" || partial)) fs::remove(e.path());
    if (partial && name.rfind("manifest.json", 0) == 0) fs::remove(e.path());
  }
}

// RGB (in RGB order) and depth on the RGB grid, both letterboxed; DataError naming the file.
std::pair<cv::Mat, cv::Mat> load_pair(const Dataset& d, const Image& im, int size, DetectionShardSummary& summary) {
  const fs::path rgb_path = d.root / im.rgb;
  check_image_header(rgb_path, {im.rgb});  // before the decoder allocates by the header
  cv::Mat rgb = cv::imread(rgb_path.string(), cv::IMREAD_COLOR);
  if (rgb.empty()) fail({im.rgb}, "missing or unreadable RGB image " + rgb_path.string());
  if (rgb.cols != im.width || rgb.rows != im.height)
    fail({im.rgb}, "image is " + std::to_string(rgb.cols) + "x" + std::to_string(rgb.rows) + ", dataset.json says " +
                       std::to_string(im.width) + "x" + std::to_string(im.height));
  cv::cvtColor(rgb, rgb, cv::COLOR_BGR2RGB);
  cv::Mat depth(rgb.size(), CV_16UC1, cv::Scalar(0));
  if (!im.depth.empty()) {
    check_image_header(d.root / im.depth, {im.depth});
    depth = cv::imread((d.root / im.depth).string(), cv::IMREAD_UNCHANGED);
    if (depth.empty()) fail({im.depth}, "missing or unreadable depth image");
    if (depth.type() != CV_16UC1) fail({im.depth}, "depth image is not 16-bit single-channel");
    // Nearest-neighbour: interpolated depth would invent distances at object edges.
    if (depth.size() != rgb.size()) {
      if (summary.depth_resized++ == 0) {
        std::ostringstream example;
        example << im.depth << ": " << depth.cols << "x" << depth.rows << " -> " << rgb.cols << "x" << rgb.rows << " (x"
                << std::setprecision(3) << static_cast<double>(rgb.cols) / depth.cols << ")";
        summary.depth_resized_example = example.str();
      }
      cv::resize(depth, depth, rgb.size(), 0, 0, cv::INTER_NEAREST);
    }
  }
  return {augment::letterbox_image(rgb, size, cv::INTER_LINEAR, cv::Scalar::all(114)),
          augment::letterbox_image(depth, size, cv::INTER_NEAREST, cv::Scalar(0))};
}

}  // namespace

DetectionShardSummary write_detection_shards(const Dataset& all, const fs::path& out, const DetectionShardOptions& o) {
  if (o.size < 32) fail("shards: --size must be at least 32");
  if (o.images_per_shard < 1) fail("shards: images per shard must be at least 1");
  Dataset d = o.split.empty() ? all : select(all, o.split, "");
  if (o.images > 0) {
    if (o.images > d.images.size())
      fail("shards: --images " + std::to_string(o.images) + ": the selection has " + std::to_string(d.images.size()) +
           " images" + (o.split.empty() ? std::string() : " (split " + o.split + ")"));
    std::stable_sort(d.images.begin(), d.images.end(), [&](const Image& a, const Image& b) {
      return hash_keys(o.order_seed, hash_string(a.rgb)) < hash_keys(o.order_seed, hash_string(b.rgb));
    });
    d.images.resize(o.images);
  }
  std::unordered_map<int, std::vector<const Annotation*>> boxes;
  for (const auto& a : d.annotations) boxes[a.image_id].push_back(&a);
  // One writer per output folder, and a clean restart: the old manifest goes first (so that an
  // interrupted run never leaves a manifest describing shards of another run), then every shard
  // and partial file a previous run left, so that a run writing fewer shards leaves no stale ones.
  const DirectoryLock lock(out, "labels shards");
  remove_previous_output(out);
  DetectionShardSummary summary;
  nlohmann::json shards = nlohmann::json::array();
  std::unique_ptr<ShardWriter> writer;
  std::string name;
  auto close_shard = [&] {
    if (!writer) return;
    const std::size_t images = writer->images(), n = writer->boxes();
    const std::string digest = writer->finish();
    shards.push_back({{"file", name}, {"images", images}, {"boxes", n}, {"digest", digest}});
    summary.images += images;
    summary.boxes += n;
    writer.reset();
  };
  for (const auto& im : d.images) {
    std::pair<cv::Mat, cv::Mat> pair;
    try {
      pair = load_pair(d, im, o.size, summary);
    } catch (const DataError& e) {
      summary.skipped.push_back({im.rgb, e.what()});
      continue;
    }
    if (!writer) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "det-%05zu.h5", static_cast<std::size_t>(shards.size()));
      name = buf;
      writer = std::make_unique<ShardWriter>(out / name, d, o);
    }
    writer->add(pair.first, pair.second, augment::letterbox_for({im.width, im.height}, o.size), im, boxes[im.id]);
    if (writer->images() == static_cast<std::size_t>(o.images_per_shard)) close_shard();
  }
  close_shard();
  summary.shards = shards.size();
  if (summary.images == 0)
    fail("shards: no image could be written (" + std::to_string(summary.skipped.size()) + " skipped" +
         (summary.skipped.empty() ? std::string() : "; the first: " + summary.skipped[0].reason) + ")");
  nlohmann::json categories = nlohmann::json::array();
  for (const auto& c : d.categories) categories.push_back({{"id", c.id}, {"name", c.name}});
  nlohmann::json skipped = nlohmann::json::array();
  for (const auto& s : summary.skipped) skipped.push_back({{"image", s.file}, {"reason", s.reason}});
  nlohmann::json manifest = {{"format_version", kDetectionShardWriteVersion},
                             {"kind", "detection-shards"},
                             {"dataset", d.name},
                             {"split", o.split},
                             {"size", o.size},
                             {"categories", categories},
                             {"images", summary.images},
                             {"boxes", summary.boxes},
                             {"shards", shards},
                             {"skipped", skipped}};
  if (o.images > 0) manifest["budget"] = {{"images", o.images}, {"order_seed", o.order_seed}};
  write_json_atomic(out / "manifest.json", manifest);
  return summary;
}

}  // namespace timclr::shards
