#pragma once
// The options the job verbs declare, as `timclr learn options` prints them (study::JobOptions
// reads them): `timclr pretrain`'s, each learner's, `timclr finetune`'s.
#include <nlohmann/json.hpp>

namespace timclr::cli {

nlohmann::json job_options_json();

}  // namespace timclr::cli
