#include "libdata/shards/preview.hpp"

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libdata/augment/view_transform.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"

namespace timclr::shards {

namespace {

constexpr int kLabelHeight = 22;
constexpr int kGap = 4;
const cv::Scalar kBackground(40, 40, 40);
const cv::Scalar kText(235, 235, 235);

struct Layout {
  int frame_width = 0;  // frames keep their aspect ratio; views are square
  int view_width = 0;
  int height = 0;
  int row_width() const { return 4 * frame_width + 4 * view_width + 9 * kGap; }
};

void put_label(cv::Mat& sheet, const std::string& text, cv::Point origin) {
  cv::putText(sheet, text, origin + cv::Point(0, 15), cv::FONT_HERSHEY_SIMPLEX, 0.45, kText, 1, cv::LINE_AA);
}

// Pastes `image` (already BGR) scaled to width x layout.height at x, returning the next x.
int paste(cv::Mat& sheet, const cv::Mat& image, int x, int y, int width, int height) {
  cv::Mat scaled;
  cv::resize(image, scaled, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  scaled.copyTo(sheet(cv::Rect(x, y, width, height)));
  return x + width + kGap;
}

cv::Mat to_bgr(const cv::Mat& rgb) {
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

void render_row(cv::Mat& sheet, const PairRecord& record, std::size_t pair, const PreviewConfig& config,
                const Layout& layout, int y) {
  const auto& meta = record.meta;
  put_label(sheet,
            "pair " + std::to_string(pair) + "  " + meta.sample + "  t1 " + std::to_string(meta.t1) + "  t2 " +
                std::to_string(meta.t2),
            cv::Point(kGap, y));
  y += kLabelHeight;
  int x = kGap;
  for (int t = 0; t < 2; ++t) {
    x = paste(sheet, to_bgr(record.rgb[t]), x, y, layout.frame_width, layout.height);
    x = paste(sheet, depth::colorize_depth(record.depth[t], config.depth_near_mm, config.depth_far_mm), x, y,
              layout.frame_width, layout.height);
  }
  // Keyed on the plan index when the shard has one, as training and `pairs build --views` draw.
  const std::uint64_t key = meta.plan_pair >= 0 ? static_cast<std::uint64_t>(meta.plan_pair) : pair;
  for (std::uint64_t v = 0; v < 2; ++v) {
    const auto params =
        augment::draw_view_params(config.augment, {config.seed, config.epoch, key, v}, record.rgb[v].size());
    const auto view = augment::apply_view(params, config.augment, record.rgb[v], record.depth[v]);
    x = paste(sheet, to_bgr(view.rgb), x, y, layout.view_width, layout.height);
    x = paste(sheet, depth::colorize_depth(view.depth, config.depth_near_mm, config.depth_far_mm), x, y,
              layout.view_width, layout.height);
  }
}

void render_titles(cv::Mat& sheet, const Layout& layout) {
  const char* titles[] = {"t1 RGB",     "t1 depth",     "t2 RGB",     "t2 depth",
                          "view 1 RGB", "view 1 depth", "view 2 RGB", "view 2 depth"};
  int x = kGap;
  for (int column = 0; column < 8; ++column) {
    put_label(sheet, titles[column], cv::Point(x, 0));
    x += (column < 4 ? layout.frame_width : layout.view_width) + kGap;
  }
}

// The depth colour scale under the rows: near ... far in metres, and what black means.
void render_legend(cv::Mat& sheet, const PreviewConfig& config, int y) {
  depth::draw_depth_legend(sheet, cv::Point(kGap, y), config.depth_near_mm, config.depth_far_mm, kText);
}

}  // namespace

cv::Mat render_contact_sheet(const PairSource& source, const PreviewConfig& config) {
  if (source.size() == 0) fail("preview: the cache holds no pairs");
  if (config.pairs == 0) fail("preview: --pairs must be at least 1");
  const std::size_t rows = std::min(config.pairs, source.size());
  std::vector<std::size_t> picks(rows);
  for (std::size_t r = 0; r < rows; ++r) picks[r] = r * source.size() / rows;

  const PairRecord first = source.read(picks[0]);
  Layout layout;
  layout.height = config.cell_height;
  layout.view_width = config.cell_height;
  layout.frame_width = std::max(1, first.rgb[0].cols * config.cell_height / std::max(1, first.rgb[0].rows));
  const int row_height = kLabelHeight + layout.height + kGap;
  const int legend_y = kLabelHeight + static_cast<int>(rows) * row_height;
  cv::Mat sheet(legend_y + kLabelHeight, layout.row_width(), CV_8UC3, kBackground);
  render_titles(sheet, layout);
  for (std::size_t r = 0; r < rows; ++r) {
    const PairRecord record = r == 0 ? first : source.read(picks[r]);  // cv::Mat copies share pixels
    render_row(sheet, record, picks[r], config, layout, kLabelHeight + static_cast<int>(r) * row_height);
  }
  render_legend(sheet, config, legend_y);
  return sheet;
}

std::size_t write_contact_sheet(const PairSource& source, const PreviewConfig& config,
                                const std::filesystem::path& out) {
  const cv::Mat sheet = render_contact_sheet(source, config);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", sheet, png)) fail(Where(out.string()), "could not encode the contact sheet as PNG");
  write_file_atomic(out, std::string(png.begin(), png.end()));
  return std::min(config.pairs, source.size());
}

}  // namespace timclr::shards
