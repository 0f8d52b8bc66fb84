#include "libdata/annotations/formats/export_images.hpp"

#include "libdata/core/error.hpp"

namespace timclr::annotations::export_detail {

void place_image(const fs::path& source, const fs::path& target, ExportOptions::Images mode) {
  std::error_code ec;
  fs::create_directories(target.parent_path(), ec);
  if (!ec) {
    if (mode == ExportOptions::Images::kCopy)
      fs::copy_file(source, target, fs::copy_options::overwrite_existing, ec);
    else
      fs::create_symlink(fs::absolute(source).lexically_normal(), target, ec);
  }
  if (ec)
    fail({target.string()}, std::string(mode == ExportOptions::Images::kCopy ? "cannot copy " : "cannot link to ") +
                                source.string() + ": " + ec.message());
}

void publish_folder(const fs::path& built, const fs::path& target) {
  fs::remove_all(target);  // does not follow symbolic links
  fs::rename(built, target);
}

}  // namespace timclr::annotations::export_detail
