// A run's config.json as `--config RUN/config.json` and `--resume` read it: read_json, then the
// declared settings' one resolution (resolve_settings, typed_option) and their binding to the
// structs (apply_settings), here with libdata's tables (the views of pretrain, the detection
// augmentation of finetune); other keys are a run's own and skipped as the jobs skip theirs.
#include "libdata/augment/view_params.hpp"
#include "libdata/batches/detection_augment.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/options.hpp"
#include "tests/fuzz/fuzz_support.hpp"

namespace {

template <class Config>
void resolve(const nlohmann::json& given) {
  const auto& settings = Config::settings();
  const auto decls = timclr::declarations(settings);
  std::vector<std::string> others;
  if (given.is_object())
    for (const auto& [key, value] : given.items()) {
      bool declared = false;
      for (const auto& d : decls) declared = declared || d.name == key;
      if (!declared) others.push_back(key);
    }
  Config config;
  timclr::apply_settings(config, settings, timclr::resolve_settings(decls, given, "config.json", others));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace timclr;
  fuzz::fresh_scratch();
  const auto file = fuzz::put("config.json", fuzz::text(data, size));
  fuzz::refuses_or_reads([&] {
    const auto given = read_json(file);
    resolve<augment::AugmentConfig>(given);
    resolve<batches::DetectionAugmentConfig>(given);
  });
  return 0;
}
