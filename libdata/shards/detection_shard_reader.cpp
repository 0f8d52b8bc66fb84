#include "libdata/shards/detection_shard_reader.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <nlohmann/json.hpp>
#include <unordered_set>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/json_fields.hpp"
#include "libdata/shards/h5.hpp"
#include "libdata/shards/pair_chunks.hpp"

namespace timclr::shards {
namespace {

bool readable_version(std::int64_t v) { return v == 1 || v == shards::kDetectionShardWriteVersion; }

void expect_type(const h5::Handle& dataset, H5T_class_t cls, std::size_t bytes, const char* expected) {
  const h5::ElementType type = h5::element_type(dataset);
  if (type.type_class != cls || type.bytes != bytes)
    fail({dataset.what()}, std::string("expected ") + expected + " elements");
}

void expect_dims(const h5::Handle& dataset, const std::vector<hsize_t>& expected) {
  const std::vector<hsize_t> got = h5::dims(dataset);
  if (got == expected) return;
  auto shape = [](const std::vector<hsize_t>& d) {
    std::string s;
    for (hsize_t v : d) s += (s.empty() ? "" : ",") + std::to_string(v);
    return "[" + s + "]";
  };
  fail({dataset.what()}, "shape " + shape(got) + ", expected " + shape(expected) + " from the manifest");
}

template <typename T>
std::vector<T> read_table(const h5::Handle& file, const char* name, H5T_class_t cls, hid_t memory_type,
                          const std::vector<hsize_t>& dims, const char* type_name) {
  const h5::Handle d = h5::open_dataset(file, name);
  expect_type(d, cls, sizeof(T), type_name);
  expect_dims(d, dims);
  std::size_t n = 1;
  for (hsize_t v : dims) n *= static_cast<std::size_t>(v);
  std::vector<T> values(n);
  if (n > 0) h5::read_rows(d, memory_type, 0, dims[0], values.data());
  return values;
}

const nlohmann::json& member(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) fail({where}, std::string("missing \"") + key + "\"");
  return j.at(key);
}

std::int64_t int_member(const nlohmann::json& j, const char* key, const std::string& where) {
  const nlohmann::json& v = member(j, key, where);
  const auto n = integer_in(v, 0);
  if (!n) fail({where}, std::string("\"") + key + "\" must be a non-negative integer");
  return *n;
}

// True when `dataset` stores one image per chunk (chunk {1, rest of the shape}) with no filter
// or deflate alone, the layout write_detection_shards uses: such chunks are read raw and
// inflated outside HDF5's lock. Anything else goes through H5Dread.
bool one_image_chunks(const h5::Handle& dataset, bool* deflated) {
  const std::vector<H5Z_filter_t> f = h5::filters(dataset);
  if (!(f.empty() || (f.size() == 1 && f[0] == H5Z_FILTER_DEFLATE))) return false;
  *deflated = !f.empty();
  const std::vector<hsize_t> chunk = h5::chunk_dims(dataset);
  std::vector<hsize_t> shape = h5::dims(dataset);
  shape[0] = 1;
  return chunk == shape;
}

}  // namespace

// One open shard: its handles and its small tables, checked against the manifest entry.
class DetectionShardFile {
 public:
  DetectionShardFile(const std::filesystem::path& path, std::size_t images, std::size_t boxes, int size,
                     const std::unordered_set<int>& categories)
      : path_(path.string()), images_(images), size_(static_cast<hsize_t>(size)) {
    file_ = h5::open_file(path);
    const auto version = h5::int_attribute(file_, "format_version");
    if (!readable_version(version))
      fail({path_}, "format_version " + std::to_string(version) + " is not supported (this timclr reads 1 and " +
                        std::to_string(shards::kDetectionShardWriteVersion) + ")");
    if (h5::int_attribute(file_, "size") != size)
      fail({path_}, "size attribute " + std::to_string(h5::int_attribute(file_, "size")) +
                        " differs from the manifest's " + std::to_string(size));
    const auto n = static_cast<hsize_t>(images), m = static_cast<hsize_t>(boxes);
    rgb_ = h5::open_dataset(file_, "rgb");
    expect_type(rgb_, H5T_INTEGER, 1, "uint8");
    expect_dims(rgb_, {n, size_, size_, 3});
    depth_ = h5::open_dataset(file_, "depth");
    expect_type(depth_, H5T_INTEGER, 2, "uint16");
    expect_dims(depth_, {n, size_, size_});
    // Raw chunks hold the file's byte order; the writer stores little-endian, as x86 and ARM use.
    direct_ = one_image_chunks(rgb_, &rgb_deflated_) && one_image_chunks(depth_, &depth_deflated_) &&
              h5::native_order(h5::element_type(depth_), H5T_NATIVE_UINT16);
    letterbox_ = read_table<double>(file_, "letterbox", H5T_FLOAT, H5T_NATIVE_DOUBLE, {n, 3}, "float64");
    source_ = read_table<std::int32_t>(file_, "source", H5T_INTEGER, H5T_NATIVE_INT32, {n, 3}, "int32");
    box_start_ = read_table<std::int64_t>(file_, "box_start", H5T_INTEGER, H5T_NATIVE_INT64, {n}, "int64");
    box_count_ = read_table<std::int32_t>(file_, "box_count", H5T_INTEGER, H5T_NATIVE_INT32, {n}, "int32");
    boxes_ = read_table<float>(file_, "boxes", H5T_FLOAT, H5T_NATIVE_FLOAT, {m, 4}, "float32");
    box_category_ = read_table<std::int32_t>(file_, "box_category", H5T_INTEGER, H5T_NATIVE_INT32, {m}, "int32");
    if (version >= 2) {
      box_crowd_ = read_table<std::uint8_t>(file_, "box_crowd", H5T_INTEGER, H5T_NATIVE_UINT8, {m}, "uint8");
      box_area_ = read_table<double>(file_, "box_area", H5T_FLOAT, H5T_NATIVE_DOUBLE, {m}, "float64");
      for (std::size_t b = 0; b < boxes; ++b)
        if (box_crowd_[b] > 1 || !(box_area_[b] >= 0) || !std::isfinite(box_area_[b]))
          fail({path_}, "box " + std::to_string(b) + ": box_crowd must be 0 or 1 and box_area a finite number >= 0");
    }
    for (std::size_t row = 0; row < images; ++row) {
      const std::int64_t start = box_start_[row], count = box_count_[row];
      if (start < 0 || count < 0 || start + count > static_cast<std::int64_t>(boxes))
        fail({path_}, where(row) + ": box rows [" + std::to_string(start) + ", " + std::to_string(start + count) +
                          ") run outside /boxes (" + std::to_string(boxes) + " rows)");
      if (!(letterbox_[3 * row] > 0) || !std::isfinite(letterbox_[3 * row]))
        fail({path_}, where(row) + ": letterbox scale must be a positive number");
      for (std::int64_t b = start; b < start + count; ++b)
        if (!categories.count(box_category_[static_cast<std::size_t>(b)]))
          fail({path_}, where(row) + ": box " + std::to_string(b) + " has category id " +
                            std::to_string(box_category_[static_cast<std::size_t>(b)]) +
                            ", which the manifest does not list");
    }
  }

  std::size_t images() const { return images_; }

  DetectionRecord read(std::size_t row, bool planes = true) const {
    DetectionRecord r;
    if (!planes) {
      fill_labels(row, r);
      return r;
    }
    const int s = static_cast<int>(size_);
    r.rgb.create(s, s, CV_8UC3);
    cv::Mat depth(s, s, CV_16UC1);
    try {
      if (direct_) {
        // Only the chunk I/O holds the lock; inflating runs on the calling thread.
        std::vector<std::uint8_t> rgb_chunk, depth_chunk;
        {
          const auto lock = h5::lock_library();
          std::uint32_t rgb_mask = 0, depth_mask = 0;
          rgb_chunk = h5::read_chunk(rgb_, {row, 0, 0, 0}, &rgb_mask);
          depth_chunk = h5::read_chunk(depth_, {row, 0, 0}, &depth_mask);
          if (rgb_mask != 0 || depth_mask != 0) fail("a chunk was stored with a filter skipped");
        }
        decode_chunk(rgb_chunk, rgb_deflated_, 1, r.rgb.data, r.rgb.total() * 3);
        decode_chunk(depth_chunk, depth_deflated_, 1, depth.data, depth.total() * 2);  // no shuffle: bytes as stored
      } else {
        const auto lock = h5::lock_library();  // HDF5 serialises every call anyway
        h5::read_rows(rgb_, H5T_NATIVE_UINT8, row, 1, r.rgb.data);
        h5::read_rows(depth_, H5T_NATIVE_UINT16, row, 1, depth.data);
      }
    } catch (const DataError& e) {
      fail({path_}, where(row) + ": " + e.what());
    }
    if (cv::countNonZero(depth) > 0) r.depth = depth;
    fill_labels(row, r);
    return r;
  }

  void fill_labels(std::size_t row, DetectionRecord& r) const {
    r.letterbox = {letterbox_[3 * row], letterbox_[3 * row + 1], letterbox_[3 * row + 2]};
    r.image_id = source_[3 * row];
    r.source_width = source_[3 * row + 1];
    r.source_height = source_[3 * row + 2];
    const auto start = static_cast<std::size_t>(box_start_[row]);
    for (std::size_t b = start; b < start + static_cast<std::size_t>(box_count_[row]); ++b) {
      r.boxes.push_back({boxes_[4 * b], boxes_[4 * b + 1], boxes_[4 * b + 2], boxes_[4 * b + 3]});
      r.categories.push_back(box_category_[b]);
      r.crowd.push_back(box_crowd_.empty() ? 0 : box_crowd_[b]);
      // Version 1 shards: the shard box back in source pixels, w * h.
      r.area.push_back(box_area_.empty() ? static_cast<double>(boxes_[4 * b + 2]) * boxes_[4 * b + 3] /
                                               (r.letterbox.scale * r.letterbox.scale)
                                         : box_area_[b]);
    }
    r.where = path_ + ": " + where(row);
  }

  std::string where(std::size_t row) const {
    return "image " + std::to_string(row) + " (id " + std::to_string(source_[3 * row]) + ")";
  }

 private:
  std::string path_;
  std::size_t images_;
  hsize_t size_;
  h5::Handle file_, rgb_, depth_;
  bool direct_ = false, rgb_deflated_ = false, depth_deflated_ = false;
  std::vector<double> letterbox_;
  std::vector<std::int32_t> source_, box_count_, box_category_;
  std::vector<std::int64_t> box_start_;
  std::vector<float> boxes_;
  std::vector<std::uint8_t> box_crowd_;  // empty in version 1 shards
  std::vector<double> box_area_;
};

DetectionShardReader::DetectionShardReader(const std::filesystem::path& dir) {
  const std::filesystem::path manifest_path = dir / "manifest.json";
  const std::string where = manifest_path.string();
  if (!std::filesystem::exists(manifest_path))
    fail({where}, "no manifest: not a detection-shard directory (write one with `timclr labels shards`)");
  const nlohmann::json m = read_json(manifest_path);
  if (!tag_is(m, "kind", "detection-shards"))
    fail({where}, "not a detection-shard manifest (\"kind\" is not \"detection-shards\")");
  if (!readable_version(int_member(m, "format_version", where)))
    fail({where}, "format_version " + member(m, "format_version", where).dump() + " is not supported");
  const std::int64_t side = int_member(m, "size", where);
  if (side < 1 || side > 65536) fail({where}, "\"size\" " + std::to_string(side) + " is out of range");
  size_ = static_cast<int>(side);
  dataset_ = text_or(m, "dataset", "", where);
  split_ = text_or(m, "split", "", where);
  std::unordered_set<int> ids;
  const nlohmann::json& categories = member(m, "categories", where);
  if (!categories.is_array()) fail({where}, "\"categories\" must be an array");
  for (const auto& c : categories) {
    const std::int64_t id = int_member(c, "id", where + ": categories");
    if (id > 1000000 || !ids.insert(static_cast<int>(id)).second)
      fail({where}, "category id " + std::to_string(id) + " is repeated or out of range");
    category_ids_.push_back(static_cast<int>(id));
    category_names_.push_back(text_or(c, "name", "", where, "categories[]"));
  }
  const nlohmann::json& shards = member(m, "shards", where);
  if (!shards.is_array() || shards.empty()) fail({where}, "\"shards\" must be a non-empty array");
  for (const auto& entry : shards) {
    const nlohmann::json& file = member(entry, "file", where + ": shards");
    if (!file.is_string() || file.get<std::string>().empty() || file.get<std::string>().find('/') != std::string::npos)
      fail({where}, "shard \"file\" must be a plain file name");
    const auto images = static_cast<std::size_t>(int_member(entry, "images", where + ": " + file.get<std::string>()));
    const auto boxes = static_cast<std::size_t>(int_member(entry, "boxes", where + ": " + file.get<std::string>()));
    const std::filesystem::path path = dir / file.get<std::string>();
    if (!std::filesystem::exists(path)) fail({path.string()}, "shard listed in the manifest is missing");
    const auto lock = h5::lock_library();
    files_.push_back(std::make_unique<DetectionShardFile>(path, images, boxes, size_, ids));
    offsets_.push_back(offsets_.back() + images);
  }
  if (const auto n = m.contains("images") ? integer_in(m["images"], 0) : std::nullopt;
      n && static_cast<std::size_t>(*n) != size())
    fail({where}, "\"images\" is " + m["images"].dump() + " but the shards list " + std::to_string(size()));
}

DetectionShardReader::~DetectionShardReader() {
  const auto lock = h5::lock_library();
  files_.clear();
}

DetectionRecord DetectionShardReader::read(std::size_t i) const {
  if (i >= size())
    fail("image index " + std::to_string(i) + " out of range: the shards hold " + std::to_string(size()) + " images");
  const auto it = std::upper_bound(offsets_.begin(), offsets_.end(), i);
  const auto shard = static_cast<std::size_t>(it - offsets_.begin() - 1);
  return files_[shard]->read(i - offsets_[shard]);
}

DetectionRecord DetectionShardReader::read_labels(std::size_t i) const {
  if (i >= size())
    fail("image index " + std::to_string(i) + " out of range: the shards hold " + std::to_string(size()) + " images");
  const auto it = std::upper_bound(offsets_.begin(), offsets_.end(), i);
  const auto shard = static_cast<std::size_t>(it - offsets_.begin() - 1);
  return files_[shard]->read(i - offsets_[shard], /*planes=*/false);
}

}  // namespace timclr::shards
