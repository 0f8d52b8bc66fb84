#include "libdata/core/options.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "libdata/core/error.hpp"

namespace timclr {

namespace {
std::string number(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}
}  // namespace

std::string OptionRange::describe() const {
  if (!choices.empty()) {
    std::string all;
    for (const auto& c : choices) all += (all.empty() ? "" : ", ") + c;
    return "one of " + all;
  }
  if (min && max)
    return std::string(min_open ? "(" : "[") + number(*min) + ", " + number(*max) + (max_open ? ")" : "]");
  if (min) return std::string(min_open ? "> " : ">= ") + number(*min);
  if (max) return std::string(max_open ? "< " : "<= ") + number(*max);
  return "any value";
}

OptionRange at_least(double lo) {
  OptionRange r;
  r.min = lo;
  return r;
}

OptionRange above(double lo) {
  OptionRange r;
  r.min = lo;
  r.min_open = true;
  return r;
}

OptionRange between(double lo, double hi, bool lo_open, bool hi_open) {
  OptionRange r;
  r.min = lo;
  r.max = hi;
  r.min_open = lo_open;
  r.max_open = hi_open;
  return r;
}

OptionRange one_of(std::vector<std::string> names) {
  OptionRange r;
  r.choices = std::move(names);
  return r;
}

nlohmann::json typed_option(const OptionDecl& d, const nlohmann::json& v, const std::string& owner) {
  const auto& def = d.value;
  const bool ok = (def.is_number() && v.is_number() && (!def.is_number_integer() || v.is_number_integer())) ||
                  (def.is_string() && v.is_string()) || (def.is_boolean() && v.is_boolean());
  if (!ok) throw DataError(owner + ": --" + d.name + " wants a value like " + def.dump() + ", got " + v.dump());
  const auto& r = d.range;
  bool inside = true;
  if (v.is_number()) {
    const double x = v.get<double>();
    inside = std::isfinite(x) && (!r.min || (r.min_open ? x > *r.min : x >= *r.min)) &&
             (!r.max || (r.max_open ? x < *r.max : x <= *r.max));
  } else if (v.is_string() && !r.choices.empty()) {
    inside = std::find(r.choices.begin(), r.choices.end(), v.get<std::string>()) != r.choices.end();
  }
  if (!inside) {
    // JSON has no NaN or infinity (dump() writes null): say what was given.
    std::string shown = v.is_string() ? v.get<std::string>() : v.dump();
    if (v.is_number_float() && !std::isfinite(v.get<double>()))
      shown = std::isnan(v.get<double>()) ? "nan" : (v.get<double>() > 0 ? "inf" : "-inf");
    throw DataError(owner + ": --" + d.name + " " + shown + " is out of range: expected " + r.describe());
  }
  return def.is_number_float() ? nlohmann::json(v.get<double>()) : v;
}

nlohmann::json resolve_settings(const std::vector<OptionDecl>& decls, const nlohmann::json& given,
                                const std::string& owner, const std::vector<std::string>& ignored) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& d : decls) out[d.name] = d.value;
  for (const auto& item : given.items()) {
    const std::string& k = item.key();  // a named variable: C++17 lambdas cannot capture a structured binding
    if (std::find(ignored.begin(), ignored.end(), k) != ignored.end()) continue;
    const auto it = std::find_if(decls.begin(), decls.end(), [&](const OptionDecl& d) { return d.name == k; });
    if (it == decls.end()) throw DataError(owner + " has no option --" + k);
    out[k] = typed_option(*it, item.value(), owner);
  }
  return out;
}

std::vector<OptionDecl> merge_options(std::vector<OptionDecl> a, const std::vector<OptionDecl>& b) {
  for (const auto& d : b) {
    bool replaced = false;
    for (auto& e : a)
      if (e.name == d.name) e = d, replaced = true;
    if (!replaced) a.push_back(d);
  }
  return a;
}

std::map<std::string, nlohmann::json> resume_defaults(const std::vector<const std::vector<OptionDecl>*>& decls) {
  std::map<std::string, nlohmann::json> out;
  for (const auto* list : decls)
    for (const auto& d : *list)
      if (!d.before.is_null()) out.emplace(d.name, d.before);
  return out;
}

nlohmann::json options_to_json(const std::vector<OptionDecl>& decls) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& d : decls) {
    nlohmann::json range = nlohmann::json::object();
    if (d.range.min) range["min"] = *d.range.min;
    if (d.range.max) range["max"] = *d.range.max;
    if (d.range.min_open) range["min_open"] = true;
    if (d.range.max_open) range["max_open"] = true;
    if (!d.range.choices.empty()) range["choices"] = d.range.choices;
    out.push_back({{"name", d.name}, {"default", d.value}, {"help", d.help}, {"range", range}});
  }
  return out;
}

std::vector<OptionDecl> options_from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array()) throw DataError(where + ": expected a list of declared options");
  std::vector<OptionDecl> out;
  for (std::size_t k = 0; k < j.size(); ++k) {
    const auto& e = j[k];
    const std::string at = where + "[" + std::to_string(k) + "]";
    if (!e.is_object() || !e.contains("name") || !e["name"].is_string() || !e.contains("default") ||
        !(e["default"].is_primitive() && !e["default"].is_null()))
      throw DataError(at + ": expected {\"name\": text, \"default\": a number, bool or text, ...}");
    OptionRange range;
    const auto& r = e.contains("range") ? e["range"] : nlohmann::json::object();
    if (!r.is_object()) throw DataError(at + ".range: expected an object");
    for (const char* end : {"min", "max"})
      if (r.contains(end) && !r[end].is_number()) throw DataError(at + ".range." + end + ": expected a number");
    if (r.contains("min")) range.min = r["min"].get<double>();
    if (r.contains("max")) range.max = r["max"].get<double>();
    range.min_open = r.contains("min_open") && r["min_open"] == true;
    range.max_open = r.contains("max_open") && r["max_open"] == true;
    if (r.contains("choices")) {
      if (!r["choices"].is_array()) throw DataError(at + ".range.choices: expected a list of names");
      for (const auto& c : r["choices"]) {
        if (!c.is_string()) throw DataError(at + ".range.choices: expected a list of names");
        range.choices.push_back(c.get<std::string>());
      }
    }
    const std::string help = e.contains("help") && e["help"].is_string() ? e["help"].get<std::string>() : "";
    out.push_back({e["name"].get<std::string>(), e["default"], help, range});
  }
  return out;
}

}  // namespace timclr
