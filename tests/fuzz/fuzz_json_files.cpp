// The JSON files timclr reads besides annotations, each through the reader its verb uses, chosen
// by the input's first byte: an NTU catalog (pairs build), a registration table (pairs build
// --registration), a sequences catalog (pairs build --sequences), a unified dataset.json (every
// labels verb), a COCO ground truth and a COCO results file (eval coco), a pair-cache manifest.
#include "libdata/annotations/dataset.hpp"
#include "libdata/core/files.hpp"
#include "libdata/eval/coco_results.hpp"
#include "libdata/ntu/catalog.hpp"
#include "libdata/registration/depth_to_color.hpp"
#include "libdata/sequences/sequence_catalog.hpp"
#include "libdata/shards/manifest.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace timclr;
  if (size == 0) return 0;
  fuzz::fresh_scratch();
  const auto file = fuzz::put("file.json", fuzz::text(data + 1, size - 1));
  fuzz::refuses_or_reads([&] {
    switch (data[0] % 7) {
      case 0:
        ntu::Catalog::from_json(read_json(file));
        break;
      case 1:
        registration::RegistrationTable::from_json(read_json(file));
        break;
      case 2:
        sequences::SequenceCatalog::from_json(read_json(file), file.string());
        break;
      case 3:
        annotations::read_dataset(file);
        break;
      case 4:
        eval::read_coco_ground_truth(file);
        break;
      case 5:
        eval::read_coco_results(file);
        break;
      default:
        shards::Manifest::from_json(read_json(file), file.string());
        break;
    }
  });
  return 0;
}
