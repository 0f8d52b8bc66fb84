#pragma once
// Declared options: a setting's flag, default (which fixes its type), help and allowed range,
// written once by the code that consumes it; --help, --list-learners, the parsers, validation and
// config.json are generated from these declarations (the augmentations, the encoder, the
// learners, the detector, the runner). Plain JSON, no libtorch: libdata's structs declare theirs.
//
// A Setting binds a declaration to the member of the struct that consumes it: the member's
// default initialiser is the option's default (read from a default-constructed struct), and
// apply_settings() writes a resolved value into that member, so a flag keeps one name, one
// type and one default from the command line to the code that uses it:
//   struct AugmentConfig { double crop_min = 0.2; ...
//     static const std::vector<Setting<AugmentConfig>>& settings(); };
//   settings: { setting("crop-min", &AugmentConfig::crop_min, "help", between(0, 1, true)) }
//   job:      apply_settings(config.augment, AugmentConfig::settings(), resolved_json);
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace timclr {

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
  // For a setting added after runs began to record their settings: the value that means what
  // runs made before it did (--freeze none); a --resume of such a run, whose config.json lacks
  // the key, accepts it at that value (resume_defaults). Null: recorded from the first run.
  nlohmann::json before = nullptr;
};

// `decls`' settings added later (OptionDecl::before), each with its old meaning, by name.
std::map<std::string, nlohmann::json> resume_defaults(const std::vector<const std::vector<OptionDecl>*>& decls);

// `v` as the type of the declaration's default, inside its range; DataError naming `owner`,
// the flag, the value and the allowed range otherwise.
nlohmann::json typed_option(const OptionDecl& decl, const nlohmann::json& v, const std::string& owner);

// Every declaration's default, overridden by `given` (keys in `ignored` skipped), each value
// checked by typed_option. DataError "<owner> has no option --x" for an undeclared key. The one
// resolution of declared options: jobs, learners and the data verbs' flags all go through it.
nlohmann::json resolve_settings(const std::vector<OptionDecl>& decls, const nlohmann::json& given,
                                const std::string& owner, const std::vector<std::string>& ignored = {});

// Concatenates option lists (later ones override earlier defaults of the same name).
std::vector<OptionDecl> merge_options(std::vector<OptionDecl> a, const std::vector<OptionDecl>& b);

// Declarations as JSON and back, for a process that checks settings without the code that
// declares them (the study, against `timclr learn options`): [{"name", "default", "help",
// "range": {"min", "max", "min_open", "max_open", "choices"}}], each range key only when set.
// options_from_json(options_to_json(d)) checks every value as `d` does; DataError "WHERE: ..."
// on another shape.
nlohmann::json options_to_json(const std::vector<OptionDecl>& decls);
std::vector<OptionDecl> options_from_json(const nlohmann::json& j, const std::string& where);

// A declaration bound to a member of `Config` (see the top of this file).
template <class Config>
struct Setting {
  OptionDecl decl;
  std::function<void(Config&, const nlohmann::json&)> set;  // from a value typed_option accepted
};

// `s` marked as added after runs began: a run without it ran as `before` (OptionDecl::before).
template <class Config>
Setting<Config> added_later(Setting<Config> s, const nlohmann::json& before) {
  s.decl.before = before;
  return s;
}

// A number, integer, bool or string member; the default is `Config{}.*member`.
template <class Config, class T>
Setting<Config> setting(std::string flag, T Config::*member, std::string help, OptionRange range = {}) {
  const Config defaults{};
  return {{std::move(flag), nlohmann::json(defaults.*member), std::move(help), std::move(range)},
          [member](Config& c, const nlohmann::json& v) { c.*member = v.template get<T>(); }};
}

// An enumerated member written as one of `names` on the command line and in config.json (the
// range is one_of their names); the default is the name of `Config{}.*member`, which must be
// one of them.
template <class Config, class E>
Setting<Config> named_setting(std::string flag, E Config::*member, std::vector<std::pair<std::string, E>> names,
                              std::string help) {
  const Config defaults{};
  std::vector<std::string> choices;
  std::string fallback;
  for (const auto& [name, value] : names) {
    choices.push_back(name);
    if (value == defaults.*member) fallback = name;
  }
  return {{std::move(flag), fallback, std::move(help), one_of(choices)},
          [member, names](Config& c, const nlohmann::json& v) {
            for (const auto& [name, value] : names)
              if (v.template get<std::string>() == name) c.*member = value;
          }};
}

// The declarations of a struct's settings, in order.
template <class Config>
std::vector<OptionDecl> declarations(const std::vector<Setting<Config>>& settings) {
  std::vector<OptionDecl> out;
  for (const auto& s : settings) out.push_back(s.decl);
  return out;
}

// Writes every setting present in `resolved` (a config whose values typed_option or
// resolve_declared already checked) into `config`; absent ones keep what `config` holds.
template <class Config>
void apply_settings(Config& config, const std::vector<Setting<Config>>& settings, const nlohmann::json& resolved) {
  for (const auto& s : settings)
    if (resolved.contains(s.decl.name)) s.set(config, resolved.at(s.decl.name));
}

}  // namespace timclr
