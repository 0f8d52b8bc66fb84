#pragma once
// Random access to the images of a detection-shard directory (what `timclr labels shards` writes:
// manifest.json plus det-NNNNN.h5, layout in libdata/shards/detection_shard_writer.hpp and
// schemas/detection-shards.md). The manifest and every shard's small tables (letterbox, source,
// boxes, categories) are read and checked when the reader opens; the image planes are read per
// call. Thread-safe: HDF5 calls run under h5::lock_library(), everything else on the caller.
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "libdata/augment/letterbox.hpp"
#include "libdata/shards/detection_shard_writer.hpp"

namespace timclr::shards {

// One letterboxed image with its boxes, all in shard pixels (the S x S square of the shard).
struct DetectionRecord {
  cv::Mat rgb;                   // CV_8UC3, RGB order, S x S, padding 114 grey
  cv::Mat depth;                 // CV_16UC1 millimetres, S x S, padding 0; empty when the image has no depth
  augment::Letterbox letterbox;  // shard = source * scale + pad
  int image_id = 0;              // id in the source dataset.json
  int source_width = 0, source_height = 0;
  std::vector<std::array<float, 4>> boxes;  // x, y, w, h (top-left corner and size), shard pixels
  std::vector<int> categories;              // dataset.json category id of each box
  std::vector<std::uint8_t> crowd;          // 1: a COCO crowd region (never a training target)
  std::vector<double> area;                 // COCO area of each box, source pixels
  std::string where;                        // "<shard file>: image <row> (id <id>)", for errors
};

// What the batch iterator consumes; the reader is the production implementation, tests may add
// in-memory ones.
class DetectionSource {
 public:
  virtual ~DetectionSource() = default;
  virtual std::size_t size() const = 0;
  virtual int image_size() const = 0;  // S
  // Category ids in class-index order: class index k of a batch box is category_ids()[k].
  virtual const std::vector<int>& category_ids() const = 0;
  // Image i in [0, size()); DataError naming the shard file and image on a read failure.
  virtual DetectionRecord read(std::size_t i) const = 0;
};

class DetectionShardFile;

class DetectionShardReader : public DetectionSource {
 public:
  // Opens `dir`. DataError naming the file when manifest.json is missing, not a detection-shard
  // manifest (kind "detection-shards", format_version 1 or 2), or lists a shard that is missing, whose
  // format_version / size attributes, dataset shapes or element types disagree with it, whose
  // image or box count differs from the manifest's, whose box rows run outside the box tables or
  // name a category the manifest lacks. Every check runs before an image plane is allocated.
  // Manifest keys it does not know (digests and the like) are ignored; digests are not computed.
  explicit DetectionShardReader(const std::filesystem::path& dir);
  ~DetectionShardReader() override;

  std::size_t size() const override { return offsets_.back(); }
  int image_size() const override { return size_; }
  const std::vector<int>& category_ids() const override { return category_ids_; }
  const std::vector<std::string>& category_names() const { return category_names_; }
  // Image i. Its depth is empty when the stored plane is all zeros: the writer stores zeros for
  // an image without a depth file (RGB-only datasets such as COCO), and a plane with no reading
  // at all carries nothing a detector could use either.
  DetectionRecord read(std::size_t i) const override;
  // Image i without its planes (rgb and depth empty): letterbox, source, boxes. No file I/O.
  DetectionRecord read_labels(std::size_t i) const;
  const std::string& dataset() const { return dataset_; }
  const std::string& split() const { return split_; }

 private:
  int size_ = 0;
  std::string dataset_, split_;
  std::vector<int> category_ids_;
  std::vector<std::string> category_names_;
  std::vector<std::unique_ptr<DetectionShardFile>> files_;
  std::vector<std::size_t> offsets_{0};  // offsets_[k] = images before shard k; back() = total
};

}  // namespace timclr::shards
