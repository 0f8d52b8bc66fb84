#pragma once
// Boost.Program_options flags generated from declared options (liblearn's OptionDecl), so a
// learner or runner option is declared once and appears in --help, the parser and config.json.
#include <vector>

#include <nlohmann/json.hpp>

#include "liblearn/learners/learner.hpp"
#include "tools/cli.hpp"

namespace timclr::cli {

// Adds `--<name> <value>` for each declaration, its default printed as written (a boolean
// also works as a bare switch).
void add_declared(po::options_description& options, const std::vector<learn::OptionDecl>& decls);

// The declared options the user gave explicitly (not defaulted), converted to the type of
// their default. DataError naming the flag when a value does not convert.
nlohmann::json given_values(const po::variables_map& vm, const std::vector<learn::OptionDecl>& decls);

}  // namespace timclr::cli
