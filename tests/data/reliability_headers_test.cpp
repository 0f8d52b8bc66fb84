// Reliability (issue 12, item 4 beyond HDF5): a file's own header or size never sizes an
// allocation before timclr has checked it. Forged PNG/JPEG headers, oversized annotation,
// label and skeleton files (sparse: they cost no disk), and sizes no image can have are
// refused with a DataError naming the file.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "libdata/annotations/dataset.hpp"
#include "libdata/annotations/formats/importer.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/image_header.hpp"
#include "libdata/depth/depth_frame.hpp"
#include "libdata/ntu/skeleton.hpp"
#include "support/test_support.hpp"

using namespace timclr;
namespace fs = std::filesystem;

namespace {

// Imports `root` without opening the images (nothing would contradict what the files claim).
annotations::ImportResult import_unchecked(annotations::ImportResult (*import)(const annotations::ImportOptions&),
                                           const fs::path& root) {
  annotations::ImportOptions o;
  o.root = root;
  o.check_images = false;
  return import(o);
}

std::uint32_t crc32(const std::string& bytes) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (unsigned char b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

std::string be32(std::uint32_t v) {
  return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8), static_cast<char>(v)};
}

std::string chunk(const std::string& type, const std::string& data) {
  return be32(static_cast<std::uint32_t>(data.size())) + type + data + be32(crc32(type + data));
}

// A valid PNG signature and IHDR (correct CRC) claiming width x height, then no pixel data:
// a few dozen bytes that a decoder sizes by the header.
void write_forged_png(const fs::path& path, std::uint32_t width, std::uint32_t height, int bit_depth, int colour) {
  std::string ihdr = be32(width) + be32(height);
  ihdr += {static_cast<char>(bit_depth), static_cast<char>(colour), 0, 0, 0};
  std::ofstream(path, std::ios::binary) << std::string("\x89PNG\r\n\x1a\n", 8) << chunk("IHDR", ihdr)
                                        << chunk("IDAT", "") << chunk("IEND", "");
}

// A file of `bytes` that occupies no disk (a hole), as a hostile or damaged upload can be.
void write_sparse(const fs::path& path, std::uintmax_t bytes) {
  std::ofstream(path).put('x');
  fs::resize_file(path, bytes);
}

bool skipped_with(const annotations::ImportReport& r, const std::string& a, const std::string& b) {
  for (const auto& s : r.skipped)
    if (s.reason.find(a) != std::string::npos && s.reason.find(b) != std::string::npos) return true;
  return false;
}

std::string reasons(const annotations::ImportReport& r) {
  std::string out;
  for (const auto& s : r.skipped) out += s.reason + "\n";
  return out;
}

}  // namespace

TEST(ImageHeader, ReadsTheSizeAndFormatOfPngJpegAndBmpWithoutDecoding) {
  test::ScratchDir dir("headers");
  cv::imwrite((dir / "c.png").string(), cv::Mat(30, 40, CV_8UC3, cv::Scalar::all(7)));
  cv::imwrite((dir / "d.png").string(), cv::Mat(31, 41, CV_16UC1, cv::Scalar::all(700)));
  cv::imwrite((dir / "c.jpg").string(), cv::Mat(32, 42, CV_8UC3, cv::Scalar::all(7)));
  cv::imwrite((dir / "c.bmp").string(), cv::Mat(33, 43, CV_8UC3, cv::Scalar::all(7)));
  const struct {
    const char *name, *format;
    int width, height, bits, channels;
  } cases[] = {{"c.png", "png", 40, 30, 8, 3},
               {"d.png", "png", 41, 31, 16, 1},
               {"c.jpg", "jpeg", 42, 32, 8, 3},
               {"c.bmp", "bmp", 43, 33, 8, 3}};
  for (const auto& c : cases) {
    const ImageHeader h = check_image_header(dir / c.name, {c.name});
    EXPECT_TRUE(h.known) << c.name;
    EXPECT_EQ(std::string(h.format), c.format) << c.name;
    EXPECT_EQ(h.width, c.width) << c.name;
    EXPECT_EQ(h.height, c.height) << c.name;
    EXPECT_EQ(h.bit_depth, c.bits) << c.name;
    EXPECT_EQ(h.channels, c.channels) << c.name;
  }
}

TEST(ImageHeader, PngClaimingMorePixelsThanTimclrReadsIsRefusedNamingTheFile) {
  test::ScratchDir dir("headers");
  write_forged_png(dir / "huge.png", 20000, 20000, 8, 2);
  EXPECT_LT(fs::file_size(dir / "huge.png"), 100u);
  const std::string error = test::data_error_of([&] { check_image_header(dir / "huge.png", {"huge.png"}); });
  EXPECT_NE(error.find("huge.png"), std::string::npos) << error;
  EXPECT_NE(error.find("claims 20000x20000"), std::string::npos) << error;
  // Each side within the limit, the product beyond it.
  write_forged_png(dir / "wide.png", 16000, 8000, 8, 2);
  EXPECT_NE(test::data_error_of([&] { check_image_header(dir / "wide.png", {"wide.png"}); }).find("claims 16000x8000"),
            std::string::npos);
  write_forged_png(dir / "zero.png", 0, 10, 8, 2);
  EXPECT_NE(test::data_error_of([&] { check_image_header(dir / "zero.png", {"zero.png"}); }).find("claims 0x10"),
            std::string::npos);
}

TEST(ImageHeader, JpegWithoutAFrameHeaderIsRefused) {
  test::ScratchDir dir("headers");
  std::ofstream(dir / "cut.jpg", std::ios::binary) << std::string("\xFF\xD8\xFF\xE0\x00\x10JFIF", 10);
  const std::string error = test::data_error_of([&] { check_image_header(dir / "cut.jpg", {"cut.jpg"}); });
  EXPECT_NE(error.find("cut.jpg"), std::string::npos) << error;
  EXPECT_NE(error.find("no readable frame header"), std::string::npos) << error;
}

TEST(DepthFrame, ForgedPngHeaderIsRefusedBeforeTheDecoderAllocatesByIt) {
  test::ScratchDir dir("headers");
  // 12000 x 12000 x 16 bit is 288 MB: within OpenCV's own limit (2^30 pixels), beyond timclr's.
  write_forged_png(dir / "depth.png", 12000, 12000, 16, 0);
  const std::string error =
      test::data_error_of([&] { depth::read_depth_frame(dir / "depth.png", "S001C001P001R001A001", 3); });
  EXPECT_NE(error.find("depth.png"), std::string::npos) << error;
  EXPECT_NE(error.find("claims 12000x12000"), std::string::npos) << error;
}

TEST(ImportYolo, ImageWhoseHeaderClaimsAHugeSizeIsSkippedNamingIt) {
  test::ScratchDir dir("headers");
  fs::create_directories(dir / "root/labels");
  fs::create_directories(dir / "root/images");
  std::ofstream(dir / "root/classes.txt") << "person\n";
  std::ofstream(dir / "root/labels/a.txt") << "0 0.5 0.5 0.1 0.1\n";
  write_forged_png(dir / "root/images/a.png", 30000, 30000, 8, 2);
  const auto r = import_unchecked(annotations::import_yolo,
                                  dir / "root");  // the YOLO importer opens the image for its size all the same
  EXPECT_TRUE(r.dataset.images.empty());
  EXPECT_TRUE(skipped_with(r.report, "a.png", "claims 30000x30000")) << reasons(r.report);
}

TEST(ImportYolo, LabelFileLargerThanAnyLabelFileIsSkippedUnread) {
  test::ScratchDir dir("headers");
  fs::create_directories(dir / "root/labels");
  fs::create_directories(dir / "root/images");
  std::ofstream(dir / "root/classes.txt") << "person\n";
  write_sparse(dir / "root/labels/a.txt", std::uintmax_t{1} << 30);
  cv::imwrite((dir / "root/images/a.png").string(), cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(7)));
  const auto r = import_unchecked(annotations::import_yolo, dir / "root");
  EXPECT_TRUE(r.dataset.images.empty());
  EXPECT_TRUE(skipped_with(r.report, "a.txt", "more than a YOLO label file can be")) << reasons(r.report);
}

TEST(ImportCoco, AnnotationFileLargerThanTheLimitIsRefusedUnread) {
  test::ScratchDir dir("headers");
  fs::create_directories(dir / "root");
  write_sparse(dir / "root/annotations.json", std::uintmax_t{3} << 30);
  const auto r = import_unchecked(annotations::import_coco, dir / "root");
  EXPECT_TRUE(skipped_with(r.report, "annotations.json", "more than a COCO annotation file can be"))
      << reasons(r.report);
}

TEST(ImportCoco, ImageSizeNoImageCanHaveSkipsTheImage) {
  test::ScratchDir dir("headers");
  fs::create_directories(dir / "root");
  std::ofstream(dir / "root/annotations.json") << R"({"categories": [{"id": 1, "name": "person"}],
    "images": [{"id": 1, "file_name": "a.png", "width": 1048576, "height": 1048576},
               {"id": 2, "file_name": "b.png", "width": 64, "height": 48}],
    "annotations": [{"id": 1, "image_id": 2, "category_id": 1, "bbox": [1, 2, 3, 4]}]})";
  const auto r =
      import_unchecked(annotations::import_coco, dir / "root");  // nothing would open the image to contradict the JSON
  ASSERT_EQ(r.dataset.images.size(), 1u) << reasons(r.report);
  EXPECT_EQ(r.dataset.images[0].width, 64);
  EXPECT_TRUE(skipped_with(r.report, "images[0]", "1048576x1048576 is more than timclr reads")) << reasons(r.report);
}

TEST(ImportCoco, BoxArrayOfTheWrongLengthSkipsItsImage) {
  test::ScratchDir dir("headers");
  fs::create_directories(dir / "root");
  std::ofstream(dir / "root/annotations.json") << R"({"categories": [{"id": 1, "name": "person"}],
    "images": [{"id": 1, "file_name": "a.png", "width": 64, "height": 48}],
    "annotations": [{"id": 1, "image_id": 1, "category_id": 1, "bbox": [1, 2, 3, 4, 5, 6, 7, 8, 9]}]})";
  const auto r = import_unchecked(annotations::import_coco, dir / "root");
  EXPECT_TRUE(r.dataset.images.empty());
  EXPECT_TRUE(skipped_with(r.report, "annotations[0].bbox", "must be 4 numbers")) << reasons(r.report);
}

TEST(Dataset, ImageSizeNoImageCanHaveIsInvalid) {
  annotations::Dataset d;
  annotations::Image im;
  im.id = 1, im.rgb = "a.png", im.width = 100000, im.height = 100000;
  d.images.push_back(im);
  const std::string error = test::data_error_of([&] { annotations::validate(d, "dataset.json"); });
  EXPECT_NE(error.find("images[0].width: 100000x100000 is more than timclr reads"), std::string::npos) << error;
}

TEST(Skeleton, FileLargerThanAnyRecordingIsRefusedUnread) {
  test::ScratchDir dir("headers");
  write_sparse(dir / "S001C001P001R001A001.skeleton", std::uintmax_t{2} << 30);
  const std::string error = test::data_error_of([&] { ntu::read_skeleton(dir / "S001C001P001R001A001.skeleton"); });
  EXPECT_NE(error.find("S001C001P001R001A001.skeleton"), std::string::npos) << error;
  EXPECT_NE(error.find("more than a .skeleton file can be"), std::string::npos) << error;
}

TEST(Skeleton, FrameCountBeyondAnyRecordingIsRefusedOnLineOne) {
  test::ScratchDir dir("headers");
  std::ofstream(dir / "a.skeleton") << "999999999999\n0\n";
  const std::string error = test::data_error_of([&] { ntu::read_skeleton_frame_count(dir / "a.skeleton"); });
  EXPECT_NE(error.find("a.skeleton:1"), std::string::npos) << error;
  EXPECT_NE(error.find("implausible frame count"), std::string::npos) << error;
}

TEST(Skeleton, ClaimedCountsBeyondTheContentEndAtTheFilesEnd) {
  // 100000 frames claimed, one present: the error is the missing line, not an allocation.
  const std::string error = test::data_error_of([&] { ntu::parse_skeleton("100000\n0\n", "short.skeleton"); });
  EXPECT_NE(error.find("short.skeleton:2: unexpected end of file, expected body count"), std::string::npos) << error;
}

TEST(Files, BoundedReadOfADeviceStopsAtTheLimit) {
  const std::string error = test::data_error_of([&] { read_file("/dev/zero", 1 << 16, "a test file"); });
  EXPECT_NE(error.find("/dev/zero"), std::string::npos) << error;
  EXPECT_NE(error.find("more than a test file can be (65536)"), std::string::npos) << error;
  test::ScratchDir dir("headers");
  std::ofstream(dir / "small.txt") << "hello";
  EXPECT_EQ(read_file(dir / "small.txt", 5, "a test file"), "hello");
}

TEST(ImportVoc, StatedSizeNoImageCanHaveSkipsTheFile) {
  test::ScratchDir dir("headers");
  fs::create_directories(dir / "root/Annotations");
  std::ofstream(dir / "root/Annotations/a.xml")
      << "<annotation><filename>a.png</filename><size><width>200000</width><height>200000</height>"
         "<depth>3</depth></size><object><name>person</name><bndbox><xmin>1</xmin><ymin>1</ymin>"
         "<xmax>9</xmax><ymax>9</ymax></bndbox></object></annotation>\n";
  const auto r = import_unchecked(annotations::import_voc, dir / "root");  // the XML's size is all there is
  EXPECT_TRUE(r.dataset.images.empty());
  EXPECT_TRUE(skipped_with(r.report, "a.xml", "200000x200000 is more than timclr reads")) << reasons(r.report);
}
