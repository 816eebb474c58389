#pragma once
// The key tables of the flat sections ([simulation], [fluid], [mps], [sph]): one entry per key
// with its name, type, default (the member initialiser of the section's struct), valid range and
// meaning. The parser reads through them, the resolved-scene writer writes through them and
// `ringflow keys` prints them as the Markdown tables of docs/scene-format.md (a test keeps the
// doc current). Adding a key to one of these sections is one entry here. Internal to model/.
#include <functional>
#include <map>
#include <set>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "model/reader.hpp"
#include "model/scene.hpp"

namespace ringflow::model_detail {

template <class S>
struct KeySpec {
  std::string name;
  std::string type;          // for the docs: "real > 0", "string", ...
  std::string default_text;  // for the docs: "0.2", "required", "file stem"
  std::string meaning;       // for the docs
  std::function<void(Reader&, S&, int dimension)> read;
  std::function<void(toml::table&, const S&, int dimension)> write;
};

const std::vector<KeySpec<SimulationParams>>& simulation_keys();
const std::vector<KeySpec<FluidParams>>& fluid_keys();
const std::vector<KeySpec<MpsParams>>& mps_keys();
const std::vector<KeySpec<SphParams>>& sph_keys();

// Reads every key of the table into `section` (defaults where absent) and checks the keys that
// constrain each other; unknown keys are left for Reader::finish().
void read_simulation(Reader& r, SimulationParams& s, const std::string& file_stem);
void read_fluid(Reader& r, FluidParams& f, int dimension);
void read_mps(Reader& r, MpsParams& m, int dimension);
void read_sph(Reader& r, SphParams& p, int dimension);

// motion = { type = ..., ... } (docs/scene-format.md: motions), model/motions.cpp: angles in degrees and
// rates in rpm or rad/s in the file, radians and rad/s in MotionSpec.
MotionSpec parse_motion(Reader& r, int dimension, const std::filesystem::path& scene_file);
toml::table write_motion(const MotionSpec& motion, int dimension);

// Shapes (model/shapes.cpp): the keys of a [[fluid_region]], of a [[wall]] or [[body]] (`body`:
// no tank), of a mesh shape, and a box's min/max.
void parse_box(Reader& r, int d, Vec3& mn, Vec3& mx);
MeshShape parse_mesh_shape(Reader& r, int d, const std::filesystem::path& file_path, bool with_role);
void parse_solid_shape(Reader& r, int d, const std::filesystem::path& file_path, WallSpec& w, bool body);
FluidRegion parse_fluid_region(Reader& r, int d, const std::filesystem::path& file_path, Real l0);
toml::table write_mesh_shape(const MeshShape& ms, bool with_role, int d);
toml::table write_fluid_region(const FluidRegion& fr, int d);
toml::table write_solid_shape(const WallSpec& w, int d);

// Probes (model/probes.cpp); per_type and names count and check the names over the scene.
ProbeSpec parse_probe(Reader& r, const Scene& s, const std::filesystem::path& file_path, std::map<std::string, int>& per_type,
                      std::set<std::string>& names);
toml::table write_probe(const ProbeSpec& p, int d);

template <class S>
toml::table write_section(const std::vector<KeySpec<S>>& keys, const S& section, int dimension) {
  toml::table t;
  for (const auto& k : keys) k.write(t, section, dimension);
  return t;
}

}  // namespace ringflow::model_detail
