// Relabelling: many-to-one, rename and drop through a class map; the paper's presets.
#include <nlohmann/json.hpp>

#include "libdata/annotations/operations/operations.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"

namespace timclr::annotations {

ClassMap read_class_map(const fs::path& path) {
  const nlohmann::json j = read_json(path);
  const std::string shown = path.string();
  if (!j.is_object() || !j.contains("map") || !j["map"].is_object())
    fail({shown}, "$.map: missing; expected {\"map\": {\"source\": \"target\" or null}}");
  ClassMap m;
  for (const auto& [from, to] : j["map"].items()) {
    if (to.is_null())
      m.entries[from] = std::nullopt;
    else if (to.is_string() && !to.get<std::string>().empty())
      m.entries[from] = to.get<std::string>();
    else
      fail({shown}, "map." + from + ": must be a class name or null (drop)");
  }
  if (j.contains("supercategory")) {
    if (!j["supercategory"].is_object()) fail({shown}, "supercategory: must be an object");
    for (const auto& [name, super] : j["supercategory"].items()) {
      if (!super.is_string() || (super != "person" && super != "body-part"))
        fail({shown}, "supercategory." + name + ": must be \"person\" or \"body-part\"");
      m.supercategory[name] = super.get<std::string>();
    }
  }
  if (j.contains("keep_unmapped")) {
    if (!j["keep_unmapped"].is_boolean()) fail({shown}, "keep_unmapped: must be true or false");
    m.keep_unmapped = j["keep_unmapped"].get<bool>();
  }
  return m;
}

ClassMap class_map_preset(const std::string& name) {
  ClassMap m;
  if (name == "ma-person") {
    // The paper trains one `person` class over all of MA's mobility-aid classes.
    for (const char* c : {"person", "pedestrian", "crutches", "walking_frame", "wheelchair", "push_wheelchair"})
      m.entries[c] = "person";
    m.supercategory["person"] = "person";
  } else if (name == "usar-body-parts") {
    for (const char* c : {"arm", "foot", "hand", "head", "leg", "torso"}) {
      m.entries[c] = c;
      m.supercategory[c] = "body-part";
    }
  } else {
    fail("unknown class-map preset '" + name + "' (known: ma-person, usar-body-parts)");
  }
  return m;
}

Dataset relabel(const Dataset& d, const ClassMap& map) {
  Dataset out = d;
  out.categories.clear();
  out.annotations.clear();
  std::map<int, int> new_id;  // old category id → new id (0 = dropped)
  for (const auto& c : d.categories) {
    auto e = map.entries.find(c.name);
    std::optional<std::string> target;
    if (e != map.entries.end())
      target = e->second;
    else if (map.keep_unmapped)
      target = c.name;
    else {
      std::string where;
      for (const auto& a : d.annotations)
        if (a.category_id == c.id && !a.source_file.empty()) {
          where = " (first box: " + located({a.source_file, a.source_line}, "") + ")";
          where.erase(where.find_last_of(':'), 2);
          break;
        }
      fail("class '" + c.name + "' has no entry in the class map" + where +
           "; map it to a class, to null to drop it, or set \"keep_unmapped\": true");
    }
    if (!target) {
      new_id[c.id] = 0;
      continue;
    }
    auto s = map.supercategory.find(*target);
    new_id[c.id] = out.ensure_category(*target, s != map.supercategory.end() ? s->second : std::string());
  }
  for (const auto& a : d.annotations) {
    const int id = new_id[a.category_id];
    if (id == 0) continue;
    Annotation b = a;
    b.category_id = id;
    out.add_annotation(std::move(b));
  }
  return out;
}

}  // namespace timclr::annotations
