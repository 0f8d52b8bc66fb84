#pragma once
// Boost.Program_options flags generated from declared options (libdata/core/options.hpp), so a
// setting is declared once, by the struct that consumes it, and appears in --help, the parser
// and config.json. Used by the data verbs (shards preview) and the learner verbs alike.
#include <vector>

#include <nlohmann/json.hpp>

#include "libdata/core/options.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

// Adds `--<name> <value>` for each declaration, its default printed as written (a boolean
// also works as a bare switch).
void add_declared(po::options_description& options, const std::vector<OptionDecl>& decls);

// The declared options the user gave explicitly (not defaulted), converted to the type of
// their default. DataError naming the flag when a value does not convert.
nlohmann::json given_values(const po::variables_map& vm, const std::vector<OptionDecl>& decls);

// Every declaration's default, overridden by what the user gave (given_values), each checked
// against its range (typed_option: DataError naming `owner`, the flag and the range).
nlohmann::json declared_values(const po::variables_map& vm, const std::vector<OptionDecl>& decls,
                               const std::string& owner);

}  // namespace timclr::cli
