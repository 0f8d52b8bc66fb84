// Study files as study run and study report plan them (liblearn/study/study_plan.hpp): the file
// read, --set overrides from the input's second part (one per line), and the plan made.
#include <sstream>

#include "liblearn/study/study_plan.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace timclr;
  const auto root = fuzz::fresh_scratch();
  const auto files = fuzz::parts(fuzz::text(data, size), 2);
  const auto file = fuzz::put("study.json", files[0]);
  std::vector<std::string> overrides;
  std::istringstream lines(files[1]);
  for (std::string line; std::getline(lines, line) && overrides.size() < 8;) overrides.push_back(line);
  fuzz::refuses_or_reads([&] { study::plan_json(study::load_plan(file, overrides, root / "out")); });
  return 0;
}
