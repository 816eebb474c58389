#include "model/probes.hpp"

#include <algorithm>

#include "model/keys.hpp"

namespace ringflow::model_detail {

// [[probe]] (docs/scene-format.md: probes): the type, a name unique among its type (default: the type
// and its index), and the keys of the type.
ProbeSpec parse_probe(Reader& r, const Scene& s, const std::filesystem::path& file_path, std::map<std::string, int>& per_type,
                      std::set<std::string>& names) {
  const int d = s.simulation.dimension;
  ProbeSpec p;
  const std::string type = r.string("type");
  if (type == "water_level" || type == "water_ring")
    r.fail("type", "\"" + type + "\" probes are planned and not available yet");
  p.type = choose<ProbeType>(r, "type");
  const std::string type_name = str(name_of(p.type));
  const int k = per_type[type_name]++;
  p.name = r.string("name", type_name + std::to_string(k));
  require(!p.name.empty() && p.name.find(',') == std::string::npos, r, "name", "must be non-empty without commas");
  if (!names.insert(type_name + ":" + p.name).second) r.fail("name", "duplicate probe name \"" + p.name + "\"");
  if (p.type == ProbeType::BodyLoad) {
    p.body = r.string("body");
    const bool known = std::any_of(s.bodies.begin(), s.bodies.end(), [&](const BodySpec& b) { return b.name == p.body; });
    if (!known) r.fail("body", "no [[body]] is named \"" + p.body + "\"");
    if (!r.has("name")) p.name = p.body;
  } else if (p.type == ProbeType::SurgeFront) {
    p.wall = r.optional_real("wall");
    p.direction = r.integer("direction", 1);
    require(p.direction == 1 || p.direction == -1, r, "direction", "must be +1 or -1");
    p.floor = r.optional_real("floor");
    p.column_width = r.optional_real("column_width");
    if (p.column_width) require(*p.column_width > 0.0, r, "column_width", "must be positive");
    p.reference = r.string("reference", "");
    if (!p.reference.empty()) {
      std::filesystem::path ref = file_path.parent_path() / p.reference;
      if (!std::filesystem::is_regular_file(ref)) r.fail("reference", "file not found: " + ref.string());
      p.reference = ref.string();
    }
  } else {
    p.position = r.vec("position", d);
    p.radius = r.optional_real("radius");
    if (p.radius) require(*p.radius > 0.0, r, "radius", "must be positive");
    const std::string expected = r.choice("expected", {"none", "hydrostatic"}, "none");
    p.hydrostatic = expected == "hydrostatic";
    p.settle_time = r.optional_real("settle_time");
    if (p.settle_time)
      require(*p.settle_time >= 0.0 && *p.settle_time < s.simulation.end_time, r, "settle_time",
              "must be in [0, end_time)");
    p.noise_window = r.real("noise_window", 0.05);
    require(p.noise_window > 0.0, r, "noise_window", "must be positive");
  }
  return p;
}

toml::table write_probe(const ProbeSpec& p, int d) {
  toml::table t{{"type", str(name_of(p.type))}, {"name", p.name}};
  if (p.type == ProbeType::BodyLoad) {
    t.insert("body", p.body);
  } else if (p.type == ProbeType::SurgeFront) {
    if (p.wall) t.insert("wall", *p.wall);
    t.insert("direction", p.direction);
    if (p.floor) t.insert("floor", *p.floor);
    if (p.column_width) t.insert("column_width", *p.column_width);
    if (!p.reference.empty()) t.insert("reference", p.reference);
  } else {
    t.insert("position", vector_array(p.position, d));
    if (p.radius) t.insert("radius", *p.radius);
    t.insert("expected", p.hydrostatic ? "hydrostatic" : "none");
    if (p.settle_time) t.insert("settle_time", *p.settle_time);
    t.insert("noise_window", p.noise_window);
  }
  return t;
}

}  // namespace ringflow::model_detail
