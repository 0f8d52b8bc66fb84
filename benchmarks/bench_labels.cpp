// Benchmark: import + relabel + split + export of ~100,000 MA boxes (annotation files only, images
// not opened). Prints seconds per stage. Usage: bench_labels [boxes] [scratch dir]
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>

#include "libdata/annotations/dataset.hpp"
#include "libdata/annotations/formats/exporter.hpp"
#include "libdata/annotations/formats/importer.hpp"
#include "libdata/annotations/operations/operations.hpp"
#include "libdata/synth/detection_synth.hpp"

namespace an = timclr::annotations;
namespace synth = timclr::synth;
namespace fs = std::filesystem;

namespace {

double seconds(const std::function<void()>& stage) {
  const auto start = std::chrono::steady_clock::now();
  stage();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  const long boxes = argc > 1 ? std::atol(argv[1]) : 100000;
  const fs::path dir =
      argc > 2 ? fs::path(argv[2]) : fs::temp_directory_path() / ("timclr-bench-labels-" + std::to_string(::getpid()));
  synth::DetectionSynthOptions so;
  so.out = dir / "ma";
  so.max_figures = 8;  // frames hold 1..8 people, every fifth none: ~3.6 boxes a frame
  so.images = static_cast<int>(boxes / 3.6) + 1;
  so.write_images = false;
  an::Dataset truth;
  const double t_synth = seconds([&] { truth = synth::synth_ma(so); });
  std::printf("fixture: %zu frames, %zu boxes (%.2f s to generate, not counted)\n", truth.images.size(),
              truth.annotations.size(), t_synth);
  an::ImportOptions io;
  io.root = so.out;
  io.check_images = false;
  an::ImportResult imported;
  an::Dataset relabelled, split;
  const double t_import = seconds([&] { imported = an::import_ma(io); });
  const double t_relabel =
      seconds([&] { relabelled = an::relabel(imported.dataset, an::class_map_preset("ma-person")); });
  an::SplitOptions sp;
  sp.ratios = {{"train", 0.65}, {"test", 0.35}};
  sp.seed = 1;
  const double t_split = seconds([&] { split = an::split(relabelled, sp); });
  const double t_write = seconds([&] { an::write_dataset(dir / "dataset.json", split); });
  const double t_read = seconds([&] { split = an::read_dataset(dir / "dataset.json"); });
  const double t_coco = seconds([&] { an::export_coco(split, dir / "coco"); });
  const double t_yolo = seconds([&] { an::export_yolo(split, dir / "yolo"); });
  std::printf("import (%zu files, %zu boxes): %.3f s\n", imported.report.files, imported.report.boxes, t_import);
  std::printf("relabel ma-person: %.3f s\nsplit 65/35 by sequence: %.3f s\n", t_relabel, t_split);
  std::printf("write dataset.json: %.3f s\nread + validate dataset.json: %.3f s\n", t_write, t_read);
  std::printf("export coco: %.3f s\nexport yolo (%zu label files): %.3f s\n", t_coco, split.images.size(), t_yolo);
  std::printf("import + split + export coco: %.3f s\n", t_import + t_split + t_coco);
  std::printf("total (all stages): %.3f s\n", t_import + t_relabel + t_split + t_write + t_read + t_coco + t_yolo);
  if (argc <= 2) fs::remove_all(dir);
  return 0;
}
