#pragma once
// The unified detection record: one in-memory model that every importer fills and every exporter
// reads (mirrors schemas/detection-dataset.schema.json). Image paths are relative to `root`.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace timclr::annotations {

namespace fs = std::filesystem;

// Version of the on-disk JSON layout; bumped when a field changes meaning.
constexpr int kFormatVersion = 1;

// A recorded factor of an image or box: a category ("low", "sitting") or an amount (0.42).
using FactorValue = std::variant<std::string, double>;
using Factors = std::map<std::string, FactorValue>;
// The value as text: categories as they are, amounts with up to 3 decimals.
std::string factor_text(const FactorValue& value);
// {"name": "category" or amount, ...}, and back (DataError "<file>: <path>.<name>: ..." when a
// value is neither a string nor a finite number).
nlohmann::json factors_json(const Factors& factors);
Factors factors_from_json(const nlohmann::json& value, const std::string& file, const std::string& path);
// The factor `key` of a box, else of its image; nullptr when neither records it.
const FactorValue* find_factor(const Factors& box, const Factors& image, const std::string& key);

struct Category {
  int id = 0;                            // >= 1, unique
  std::string name;                      // unique
  std::string supercategory = "person";  // "person" or "body-part": what the tool maps the class to
  std::string source_supercategory;      // the source's own supercategory (COCO), written back on export
};

struct Image {
  int id = 0;                     // >= 1, unique
  std::string rgb;                // path of the RGB image, relative to the dataset root
  std::string depth;              // 16-bit depth PNG (millimetres), relative; empty when none
  std::string depth_jet;          // optional 8-bit colour-mapped depth, relative
  int width = 0, height = 0;      // of the RGB image; boxes are in these pixels
  std::string file_name;          // the source's own name (COCO's file_name), written back on export; may be empty
  std::string group;              // sequence / group id: frames of one group never straddle a split
  std::vector<std::string> tags;  // "split:train", "testset:TS2", "lighting:low", ...
  Factors factors;                // what makes the image hard (synthetic sets): light, depth defects, ...

  bool has_tag(const std::string& tag) const;
  // Value of the first "key:value" tag with this key, or empty.
  std::string tag_value(const std::string& key) const;
  // Removes every "key:..." tag and adds "key:value" (no tag when value is empty).
  void set_tag(const std::string& key, const std::string& value);
};

struct Annotation {
  int id = 0;  // >= 1, unique (pycocotools treats 0 as "unmatched")
  int image_id = 0;
  int category_id = 0;
  double x = 0, y = 0, w = 0, h = 0;  // top-left corner and size, RGB pixels
  std::optional<double> depth_m;      // centroid depth in metres, when known
  int iscrowd = 0;
  std::optional<double> area;  // COCO's `area` (source pixels) when the source gave one; else w * h
  Factors factors;             // what makes the box hard (synthetic sets): pose, visible fraction, ...
  std::string source_file;     // the annotation file it came from (relative to root), for errors
  long source_line = -1;
};

struct Dataset {
  std::string name;
  fs::path root;  // the folder image paths are relative to (absolute once read)
  std::vector<Category> categories;
  std::vector<Image> images;
  std::vector<Annotation> annotations;

  const Category* category(int id) const;
  const Category* category_named(const std::string& name) const;
  // Adds a category named `name` if absent (next free id); returns its id.
  int ensure_category(const std::string& name, const std::string& supercategory = {});
  int next_image_id() const;
  int next_annotation_id() const;
  // The one place sequential ids are given: appends `image` as id images.size() + 1 (or past the
  // last image's id, when ids were kept by add_image_as) and its `boxes` (in order) likewise,
  // each pointing at the image. Returns the image's id.
  int add_image(Image image, std::vector<Annotation> boxes = {});
  // Appends one box as id annotations.size() + 1, keeping its image_id. Returns the id.
  int add_annotation(Annotation box);
  // Appends `image` under the source's own `id`, and its boxes under their own ids where they
  // have one (>= 1), else the next free id: how a COCO import keeps the ids that the user's
  // results and ground truth name. DataError when `id` is < 1; a taken id is validate()'s to refuse.
  int add_image_as(int id, Image image, std::vector<Annotation> boxes = {});
};

// "body-part" for the six USAR body-part classes, "person" otherwise.
std::string default_supercategory(const std::string& class_name);

// JSON in the schema's layout. `root` is written as given (to_json) and resolved against the
// JSON file's folder when relative (read_dataset).
nlohmann::json to_json(const Dataset& dataset);
// Validates `value` against the schema's rules; DataError "<file>: <json path>: <problem>".
Dataset from_json(const nlohmann::json& value, const std::string& file = "dataset.json");

// Reads and validates a dataset file.
Dataset read_dataset(const fs::path& path);
// Validates, then writes atomically; `root` is stored relative to the output file's folder so
// that the JSON and the images can move together.
void write_dataset(const fs::path& path, const Dataset& dataset);

// Checks every rule of the schema on an in-memory dataset (ids, references, sizes, paths);
// DataError naming `file` and the JSON path of the first violation.
void validate(const Dataset& dataset, const std::string& file = "dataset");

}  // namespace timclr::annotations
