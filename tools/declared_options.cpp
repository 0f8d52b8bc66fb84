#include "tools/declared_options.hpp"

#include "libdata/core/error.hpp"

namespace timclr::cli {

namespace {
std::string as_written(const nlohmann::json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }
}  // namespace

void add_declared(po::options_description& options, const std::vector<OptionDecl>& decls) {
  for (const auto& d : decls) {
    auto* value = po::value<std::string>()->default_value(as_written(d.value));
    if (d.value.is_boolean()) value->implicit_value("true");
    // Checked as it parses (type and range), so that a parse alone (a study's plan-time check,
    // cli.hpp's ParseCheck) refuses a value the verb would refuse; the verbs convert again.
    value->notifier([d](const std::string& text) {
      po::variables_map one;
      one.insert({d.name, po::variable_value(boost::any(text), false)});
      const auto given = given_values(one, {d});
      if (!given.contains(d.name)) return;
      try {
        typed_option(d, given[d.name], "-");
      } catch (const DataError& e) {  // "-: --lr -1 is out of range ..." without the owner
        const std::string m = e.what();
        throw DataError(m.rfind("-: ", 0) == 0 ? m.substr(3) : m);
      }
    });
    const std::string help = d.range.empty() ? d.help : d.help + " [" + d.range.describe() + "]";
    options.add_options()(d.name.c_str(), value, help.c_str());
  }
}

nlohmann::json given_values(const po::variables_map& vm, const std::vector<OptionDecl>& decls) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& d : decls) {
    if (!vm.count(d.name) || vm[d.name].defaulted()) continue;
    const auto text = vm[d.name].as<std::string>();
    try {
      std::size_t used = 0;
      if (d.value.is_boolean()) {
        if (text == "true" || text == "1" || text == "yes")
          out[d.name] = true;
        else if (text == "false" || text == "0" || text == "no")
          out[d.name] = false;
        else
          throw std::invalid_argument("not a boolean");
      } else if (d.value.is_number_integer()) {
        out[d.name] = std::stoll(text, &used);
        if (used != text.size()) throw std::invalid_argument("trailing characters");
      } else if (d.value.is_number()) {
        out[d.name] = std::stod(text, &used);
        if (used != text.size()) throw std::invalid_argument("trailing characters");
      } else {
        out[d.name] = text;
      }
    } catch (const std::exception&) {
      throw DataError("--" + d.name + " " + text + ": expected " +
                      (d.value.is_boolean()          ? "true or false"
                       : d.value.is_number_integer() ? "an integer"
                                                     : "a number"));
    }
  }
  return out;
}

nlohmann::json declared_values(const po::variables_map& vm, const std::vector<OptionDecl>& decls,
                               const std::string& owner) {
  return resolve_settings(decls, given_values(vm, decls), owner);
}

}  // namespace timclr::cli
