#pragma once
// Declared options: a setting's flag, default (which fixes its type), help and allowed range,
// written once by the code that consumes it; --help, --list-learners, the parsers, validation and
// config.json are generated from these declarations (learners, the detector, the runner).
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace timclr::learn {

// The values a declared option allows, checked once where options are resolved
// (check_option_value): a numeric interval, each end closed, open or absent, or the names an
// enumerated string takes. Empty: any value of the option's type (paths, free text).
struct OptionRange {
  std::optional<double> min, max;
  bool min_open = false, max_open = false;
  std::vector<std::string> choices;
  bool empty() const { return !min && !max && choices.empty(); }
  // "[0, 1)", "> 0", ">= 1", "one of c3, c4, c5"
  std::string describe() const;
};
OptionRange at_least(double lo);  // [lo, inf)
OptionRange above(double lo);     // (lo, inf)
OptionRange between(double lo, double hi, bool lo_open = false, bool hi_open = false);
OptionRange one_of(std::vector<std::string> names);

// One declared option. `value` is the default and fixes the type (number, integer, string, bool).
struct OptionDecl {
  std::string name;  // flag without dashes: "lambda-rgbd"
  nlohmann::json value;
  std::string help;
  OptionRange range = {};
};

// `v` as the type of the declaration's default, inside its range; DataError naming `owner`,
// the flag, the value and the allowed range otherwise.
nlohmann::json typed_option(const OptionDecl& decl, const nlohmann::json& v, const std::string& owner);

// Concatenates option lists (later ones override earlier defaults of the same name).
std::vector<OptionDecl> merge_options(std::vector<OptionDecl> a, const std::vector<OptionDecl>& b);

}  // namespace timclr::learn
