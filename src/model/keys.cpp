#include "model/keys.hpp"

#include <cstdio>
#include <utility>
#include <variant>

#include "kernels/registry.hpp"
#include "kernels/sph_kernels.hpp"

namespace ringflow::model_detail {

namespace {

std::string number_text(Real v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  std::string text = buf;
  for (const char* exponent : {"e-0", "e+0"}) {  // 1e-06 -> 1e-6
    const auto at = text.find(exponent);
    if (at != std::string::npos) text.erase(at + 2, 1);
  }
  return text;
}

std::string quoted_list(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (k > 0) out += k + 1 == names.size() ? " or " : ", ";
    out += "`\"" + names[k] + "\"`";
  }
  return out;
}

// A real key: `ok` says whether a value is valid, `message` why not; `type` is the docs' column.
struct RealRule {
  std::function<bool(Real)> ok;
  std::string message, type;
};
RealRule positive(const std::string& unit = "") {
  return {[](Real v) { return v > 0.0; }, "must be positive" + unit, "real > 0"};
}
RealRule non_negative(const std::string& note = "") {
  return {[](Real v) { return v >= 0.0; }, "must be >= 0" + note, "real ≥ 0"};
}
// lo < v (or <=) and v < hi (or <=); the message names the interval as the docs do.
RealRule interval(Real lo, bool lo_closed, Real hi, bool hi_closed, const std::string& note = "") {
  const std::string text = std::string(lo_closed ? "[" : "(") + number_text(lo) + ", " + number_text(hi) + (hi_closed ? "]" : ")");
  return {[=](Real v) { return (lo_closed ? v >= lo : v > lo) && (hi_closed ? v <= hi : v < hi); }, "must be in " + text + note,
          "real in " + text};
}

template <class S>
KeySpec<S> real_key(const std::string& name, Real S::*member, RealRule rule, const std::string& meaning,
                    bool required = false, const std::string& default_text = "") {
  KeySpec<S> k;
  k.name = name;
  k.type = rule.type;
  k.default_text = required ? "required" : !default_text.empty() ? default_text : number_text(S{}.*member);
  k.meaning = meaning;
  k.read = [=](Reader& r, S& s, int) {
    s.*member = required ? r.real(name) : r.real(name, s.*member);
    if (!rule.ok(s.*member)) r.fail(name, rule.message);
  };
  k.write = [=](toml::table& t, const S& s, int) { t.insert(name, s.*member); };
  return k;
}

template <class S>
KeySpec<S> integer_key(const std::string& name, int S::*member, int minimum, const std::string& meaning,
                       bool required = false) {
  KeySpec<S> k;
  k.name = name;
  k.type = "integer ≥ " + std::to_string(minimum);
  k.default_text = required ? "required" : std::to_string(S{}.*member);
  k.meaning = meaning;
  k.read = [=](Reader& r, S& s, int) {
    s.*member = required ? r.integer(name) : r.integer(name, s.*member);
    if (s.*member < minimum) r.fail(name, "must be >= " + std::to_string(minimum));
  };
  k.write = [=](toml::table& t, const S& s, int) { t.insert(name, s.*member); };
  return k;
}

template <class S>
KeySpec<S> boolean_key(const std::string& name, bool S::*member, const std::string& meaning) {
  KeySpec<S> k;
  k.name = name;
  k.type = "boolean";
  k.default_text = S{}.*member ? "true" : "false";
  k.meaning = meaning;
  k.read = [=](Reader& r, S& s, int) { s.*member = r.boolean(name, s.*member); };
  k.write = [=](toml::table& t, const S& s, int) { t.insert(name, s.*member); };
  return k;
}

// A choice among the names of an enum (model/choices.hpp); "{choices}" in the meaning lists them.
template <class S, class E>
KeySpec<S> choice_key(const std::string& name, E S::*member, std::string meaning, bool required = false) {
  KeySpec<S> k;
  k.name = name;
  k.type = "string";
  k.default_text = required ? "required" : "`\"" + std::string(name_of(S{}.*member)) + "\"`";
  const auto at = meaning.find("{choices}");
  if (at != std::string::npos) meaning.replace(at, 9, quoted_list(choice_names<E>()));
  k.meaning = meaning;
  k.read = [=](Reader& r, S& s, int) {
    const std::string v = required ? r.choice(name, choice_names<E>())
                                   : r.choice(name, choice_names<E>(), std::string(name_of(s.*member)));
    s.*member = *choice_from_name<E>(v);
  };
  k.write = [=](toml::table& t, const S& s, int) { t.insert(name, std::string(name_of(s.*member))); };
  return k;
}

// A choice among the names a registry knows (the kernels list their own names).
template <class S>
KeySpec<S> name_key(const std::string& name, std::string S::*member, std::function<std::vector<std::string>()> names,
                    std::string meaning) {
  KeySpec<S> k;
  k.name = name;
  k.type = "string";
  k.default_text = "`\"" + S{}.*member + "\"`";
  const auto at = meaning.find("{choices}");
  if (at != std::string::npos) meaning.replace(at, 9, quoted_list(names()));
  k.meaning = meaning;
  k.read = [=](Reader& r, S& s, int) { s.*member = r.choice(name, names(), s.*member); };
  k.write = [=](toml::table& t, const S& s, int) { t.insert(name, s.*member); };
  return k;
}

}  // namespace

const std::vector<KeySpec<SimulationParams>>& simulation_keys() {
  using S = SimulationParams;
  static const std::vector<KeySpec<S>> keys = [] {
    std::vector<KeySpec<S>> k;
    k.push_back(choice_key<S>("method", &S::method, "{choices}", true));
    KeySpec<S> dimension = integer_key<S>("dimension", &S::dimension, 2, "2 or 3", true);
    dimension.type = "integer";
    dimension.read = [](Reader& r, S& s, int) {
      s.dimension = r.integer("dimension");
      require(s.dimension == 2 || s.dimension == 3, r, "dimension", "must be 2 or 3");
    };
    k.push_back(dimension);
    KeySpec<S> name;
    name.name = "name";
    name.type = "string";
    name.default_text = "file stem";
    name.meaning = "case name; the default output folder is `out/<name>`";
    name.read = [](Reader& r, S& s, int) {  // the stem is filled in beforehand
      s.name = r.string("name", s.name);
      require(!s.name.empty() && s.name.find('/') == std::string::npos, r, "name", "must be a non-empty name without '/'");
    };
    name.write = [](toml::table& t, const S& s, int) { t.insert("name", s.name); };
    k.push_back(name);
    k.push_back(real_key<S>("spacing", &S::spacing, positive(), "initial particle spacing l0 [m]", true));
    k.push_back(real_key<S>("end_time", &S::end_time, positive(), "simulated time [s]", true));
    k.push_back(real_key<S>("cfl", &S::cfl, interval(0.0, false, 1.0, true), "Δt = cfl·l0/u_max"));
    k.push_back(real_key<S>("dt_max", &S::dt_max, positive(), "upper bound of Δt [s]"));
    k.push_back(real_key<S>("output_interval", &S::output_interval, non_negative(" (0 = first and last frame only)"),
                            "time between frames of `particles.h5` [s]; 0 = first and last only"));
    k.push_back(real_key<S>("timeseries_interval", &S::timeseries_interval, non_negative(" (0 = every step)"),
                            "time between rows of `timeseries.csv` [s]; 0 = every step"));
    k.push_back(real_key<S>("speed_limit", &S::speed_limit, non_negative(" (0 = 10 x the expected maximum speed)"),
                            "a fluid speed above it is a numerical failure [m/s]; 0 = 10 × √(2gH), H the height of the "
                            "fluid above its lowest particle (an error when that is 0: set it)"));
    return k;
  }();
  return keys;
}

const std::vector<KeySpec<FluidParams>>& fluid_keys() {
  using S = FluidParams;
  static const std::vector<KeySpec<S>> keys = [] {
    std::vector<KeySpec<S>> k;
    k.push_back(real_key<S>("density", &S::density, positive(), "ρ [kg/m³]"));
    k.push_back(real_key<S>("kinematic_viscosity", &S::kinematic_viscosity, non_negative(),
                            "ν [m²/s]; 0 = inviscid, the viscous stages are not built"));
    KeySpec<S> gravity;
    gravity.name = "gravity";
    gravity.type = "array of `dimension` reals";
    gravity.default_text = "[0, -9.8(, 0)]";
    gravity.meaning = "g [m/s²]";
    gravity.read = [](Reader& r, S& s, int d) { s.gravity = r.vec("gravity", d, s.gravity); };
    gravity.write = [](toml::table& t, const S& s, int d) { t.insert("gravity", vector_array(s.gravity, d)); };
    k.push_back(gravity);
    return k;
  }();
  return keys;
}

// [mps] source and the parameters of every source term (mps/source_terms.hpp), read off the
// SourceTerm variant: `source` picks the alternative by its name; the chosen one's parameters
// are read with their defaults; a parameter of another source is an error unless it has that
// source's default value (it would have no effect).
namespace {
// The rule of a source parameter's interval, as the other keys state theirs (hi = 1e300: none).
template <class T>
RealRule source_rule(const mps::SourceParameter<T>& p) {
  if (p.hi >= 1e300) return p.lo_closed ? (p.lo == 0.0 ? non_negative() : interval(p.lo, true, 1e300, true)) : positive();
  return interval(p.lo, p.lo_closed, p.hi, p.hi_closed);
}

template <class T>
void read_source_parameters(Reader& r, mps::SourceTerm& chosen, const std::string& chosen_name) {
  T defaults{};
  T* own = std::get_if<T>(&chosen);
  for (const auto& p : T::parameters()) {
    const std::string key(p.key);
    Real& value = own ? own->*p.member : defaults.*p.member;
    const Real fallback = value;
    value = r.real(key, value);
    const RealRule rule = source_rule(p);
    if (!rule.ok(value)) r.fail(key, rule.message);
    if (!own && value != fallback)
      r.note(key, "applies to the " + std::string(T::name) + " source only; ignored with source = \"" + chosen_name + "\"");
  }
}

template <class T>
void write_source_parameters(toml::table& t, const mps::SourceTerm& chosen) {
  const T defaults{};
  const T* own = std::get_if<T>(&chosen);
  for (const auto& p : T::parameters()) t.insert(std::string(p.key), own ? own->*p.member : defaults.*p.member);
}

}  // namespace

static std::vector<KeySpec<MpsParams>> source_keys() {
  using S = MpsParams;
  using Alternatives = std::make_index_sequence<std::variant_size_v<mps::SourceTerm>>;
  std::vector<std::string> names;
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (names.emplace_back(std::variant_alternative_t<I, mps::SourceTerm>::name), ...);
  }(Alternatives{});
  std::vector<KeySpec<S>> k;
  KeySpec<S> source;
  source.name = "source";
  source.type = "string";
  const std::string default_name(std::visit([](const auto& a) { return a.name; }, S{}.source));
  source.default_text = "`\"" + default_name + "\"`";
  source.meaning = "PPE source: " + quoted_list(names) + " (Eq. 10 and Eq. 11, mps/source_terms.hpp); each key below "
                   "belongs to one source: the chosen source decides which apply, and a key of another "
                   "source set to other than its default is reported as ignored";
  source.read = [names, default_name](Reader& r, S& s, int) {
    const std::string chosen = r.choice("source", names, default_name);
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      ((chosen == std::variant_alternative_t<I, mps::SourceTerm>::name ? (s.source = std::variant_alternative_t<I, mps::SourceTerm>{}, 0) : 0), ...);
    }(Alternatives{});
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      (read_source_parameters<std::variant_alternative_t<I, mps::SourceTerm>>(r, s.source, chosen), ...);
    }(Alternatives{});
  };
  source.write = [](toml::table& t, const S& s, int) {
    t.insert("source", std::string(std::visit([](const auto& a) { return a.name; }, s.source)));
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      (write_source_parameters<std::variant_alternative_t<I, mps::SourceTerm>>(t, s.source), ...);
    }(Alternatives{});
  };
  k.push_back(source);
  // One documentation row per parameter (read and written with `source` above).
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    ([&] {
      using T = std::variant_alternative_t<I, mps::SourceTerm>;
      const T defaults{};
      for (const auto& p : T::parameters()) {
        KeySpec<S> row;
        row.name = std::string(p.key);
        row.type = source_rule(p).type;
        row.default_text = number_text(defaults.*p.member);
        row.meaning = std::string(p.meaning) + " (`source = \"" + std::string(T::name) + "\"`)";
        row.read = [](Reader&, S&, int) {};
        row.write = [](toml::table&, const S&, int) {};
        k.push_back(row);
      }
    }(), ...);
  }(Alternatives{});
  return k;
}

const std::vector<KeySpec<MpsParams>>& mps_keys() {
  using S = MpsParams;
  static const std::vector<KeySpec<S>> keys = [] {
    std::vector<KeySpec<S>> k;
    k.push_back(name_key<S>("kernel", &S::kernel, [] { return kernels::mps_weight_names(); },
                            "weight function: {choices} (Eq. 7 is `\"standard\"`; the forms in theory.md)"));
    const RealRule radius = interval(1.0, false, 6.0, true, " spacings");
    k.push_back(real_key<S>("radius_density", &S::radius_density, radius, "r_e of the number density, in l0"));
    k.push_back(real_key<S>("radius_gradient", &S::radius_gradient, radius, "r_e of the gradient, in l0"));
    k.push_back(real_key<S>("radius_laplacian", &S::radius_laplacian, radius,
                            "r_e of the Laplacian (viscosity and pressure equation), in l0"));
    for (auto& key : source_keys()) k.push_back(std::move(key));
    k.push_back(choice_key<S>("gradient", &S::gradient,
                              "pressure gradient: {choices}; `\"minimum\"` is Eq. 8 with the minimum pressure p̂_i; "
                              "*ringflow extension*: `\"corrected\"` multiplies Eq. 8 with p̂_i = p_i by the inverse "
                              "moment matrix of Khayyer & Gotoh (2011), exact for a linear pressure at the free surface "
                              "and the walls; `\"corrected-minimum\"` applies that matrix to the minimum-pressure form"));
    k.push_back(real_key<S>("surface_threshold", &S::surface_threshold,
                            interval(0.0, true, 1.0, false, " (0 = 0.97 in 2D, 0.98 in 3D)"),
                            "free surface where n* < threshold·n0; 0 = 0.97 in 2D, 0.98 in 3D"));
    k.push_back(real_key<S>("surface_count_threshold", &S::surface_count_threshold, interval(0.0, true, 1.0, false),
                            "*ringflow extension*: > 0 makes a particle with n* below the threshold a surface particle "
                            "only if also fewer than this fraction of the lattice's neighbour count lie within r_e "
                            "(the neighbour count of Tanaka & Masunaga 2010 as an auxiliary criterion, e.g. 0.85); "
                            "0 = off"));
    k.push_back(choice_key<S>("surface_pressure", &S::surface_pressure,
                              "the Dirichlet value of a fluid particle on the free surface: {choices}; `\"zero\"` "
                              "as in the paper; *ringflow extension*: `\"extrapolated\"` is the pressure of a linear "
                              "profile that vanishes l0/2 outside the particle, from the last step's corrected pressure "
                              "gradient along the surface normal (theory.md, \"Free surface\")"));
    k.push_back(choice_key<S>("wall_velocity", &S::wall_velocity,
                              "{choices}: the velocity wall and body particles carry in the viscous term (Eq. 9): "
                              "their own (the wall's, the body's rigid motion u_b), or the no-slip wall of Adami, Hu & "
                              "Adams 2012 (Eqs. 22–23): u_b less the Shepard mean of the fluid's velocity relative to "
                              "u_b, 2 u_b − ũ on a wall at rest (docs/bodies.md: Loads)"));
    k.push_back(real_key<S>("collision_distance", &S::collision_distance,
                            interval(0.0, true, 1.0, false, " spacings (0 = no collision model)"),
                            "collision model distance, in l0; 0 = no collision model"));
    RealRule wall = interval(0.0, true, 1.0, false);
    wall.ok = [](Real v) { return v == -1.0 || (v >= 0.0 && v < 1.0); };
    wall.message = "must be in [0, 1) spacings, or -1 for the default (the larger of collision_distance and 0.7 in 2D, 0.8 in 3D)";
    wall.type = "real in [0, 1), or -1";
    k.push_back(real_key<S>("wall_collision_distance", &S::wall_collision_distance, wall,
                            "the same for fluid–wall/dummy pairs, in l0; -1 = the larger of `collision_distance` and "
                            "0.7 in 2D, 0.8 in 3D (closes the gaps of the wall lattice, see theory.md)"));
    k.push_back(real_key<S>("collision_restitution", &S::collision_restitution, interval(0.0, true, 1.0, true),
                            "restitution coefficient e"));
    k.push_back(boolean_key<S>("clamp_negative_pressure", &S::clamp_negative_pressure,
                               "set negative pressures to 0 after the solve"));
    k.push_back(real_key<S>("compressibility", &S::compressibility, non_negative(" [1/Pa]"),
                            "α [1/Pa] on the diagonal of the pressure equation; a closed domain (no free surface) needs > 0"));
    k.push_back(choice_key<S>("preconditioner", &S::preconditioner,
                              "{choices}: IC(0), or Jacobi with a coarse correction on squares (cubes) of 3.5 l0"));
    k.push_back(real_key<S>("solver_tolerance", &S::solver_tolerance, interval(0.0, false, 1.0, false),
                            "relative residual of the pressure solve"));
    k.push_back(integer_key<S>("solver_max_iterations", &S::solver_max_iterations, 1,
                               "CG iterations per solve; solves that stop here are counted in `summary.json` "
                               "(`pressure_solver.unconverged_solves`)"));
    return k;
  }();
  return keys;
}

const std::vector<KeySpec<SphParams>>& sph_keys() {
  using S = SphParams;
  static const std::vector<KeySpec<S>> keys = [] {
    std::vector<KeySpec<S>> k;
    k.push_back(name_key<S>("kernel", &S::kernel, [] { return kernels::sph_kernel_names(); },
                            "{choices} (the Gaussian and the quintic spline reach 3h, the others 2h; docs/theory.md)"));
    k.push_back(real_key<S>("smoothing_ratio", &S::smoothing_ratio, positive(),
                            "h / l0; the wall's dummy layers reach the kernel support (2h or 3h)"));
    k.push_back(real_key<S>("sound_speed", &S::sound_speed, non_negative(),
                            "c0 of the Tait equation [m/s]; 0 = 10 × the expected maximum speed √(2gH)"));
    k.push_back(real_key<S>("artificial_viscosity", &S::artificial_viscosity, non_negative(),
                            "Monaghan's α (the paper's 0.3 in its Table 1 is this α)"));
    k.push_back(real_key<S>("density_diffusion", &S::density_diffusion, non_negative(), "δ of the δ-SPH term; 0 = off"));
    k.push_back(choice_key<S>("density_diffusion_term", &S::density_diffusion_term,
                              "{choices}: Fourtakas et al. 2019 (the hydrostatic part taken out), Molteni & "
                              "Colagrossi 2009, or Antuono et al. 2010 (the linear part taken out with renormalised "
                              "density gradients, an extra pass over the pairs: any steady pressure field that is "
                              "linear over a kernel support, also a centrifugal one, is left alone)"));
    k.push_back(choice_key<S>("integrator", &S::integrator,
                              "{choices}: two interaction passes a step, or one; with `kernel = \"hyperbolic\"` use "
                              "`\"symplectic\"` or `cfl` ≤ 0.1 (Verlet at CFL 0.2 blows up in the dam break, "
                              "docs/validation/sph.md)"));
    k.push_back(integer_key<S>("verlet_steps", &S::verlet_steps, 1, "Verlet: a first-order step every `verlet_steps` steps"));
    k.push_back(real_key<S>("neighbor_skin", &S::neighbor_skin, interval(0.0, false, 1.0, true),
                            "the pair list's skin, a fraction of the kernel support: the list holds the pairs within "
                            "(1 + skin) × the support and is rebuilt once a particle has moved half the skin. Only the "
                            "run time depends on it (docs/benchmarks.md: larger for fast flows, smaller for slow ones)"));
    k.push_back(choice_key<S>("wall_velocity", &S::wall_velocity,
                              "{choices}: the velocity wall and body particles carry in the laminar term (with "
                              "`kinematic_viscosity` > 0), as in `[mps]`: their own, or the no-slip wall of Adami, Hu & "
                              "Adams 2012 with the kernel as weight (docs/bodies.md: Loads)"));
    k.push_back(choice_key<S>("boundary", &S::boundary,
                              "{choices}: the pressure of the wall, dummy and body particles: from their own density, "
                              "which follows the continuity equation (dynamic boundary particles, Crespo et al. 2007: they "
                              "push only once the fluid has compressed them, so in an impact or at several hundred g "
                              "they hold it off the wall, docs/pump.md), or extrapolated from the fluid with "
                              "gravity and the wall's acceleration (Adami, Hu & Adams 2012, Eq. 27; docs/theory.md)"));
    return k;
  }();
  return keys;
}

void read_simulation(Reader& r, SimulationParams& s, const std::string& file_stem) {
  s.name = file_stem;
  for (const auto& k : simulation_keys()) k.read(r, s, 0);
}

void read_fluid(Reader& r, FluidParams& f, int dimension) {
  for (const auto& k : fluid_keys()) k.read(r, f, dimension);
}

void read_mps(Reader& r, MpsParams& m, int dimension) {
  for (const auto& k : mps_keys()) k.read(r, m, dimension);
  if (m.collision_distance == 0.0 && m.wall_collision_distance > 0.0)
    r.fail("wall_collision_distance", "needs the collision model (collision_distance = 0 turns it off)");
  // Measured, not assumed (docs/theory.md, "Why a source term oscillates"; issue 12 item 3): the
  // kondo weight's steep slope makes the projection's gain exceed what Eq. (11) tolerates, and the
  // 2D dam break blew up with every radius and gradient tried.
  if (m.kernel == "kondo" && std::holds_alternative<mps::KondoKoshizukaSource>(m.source))
    r.fail("kernel", "\"kondo\" with source = \"kondo-koshizuka\" is unstable: the 2D dam break blows up at "
                     "t = 0.11-0.88 s with every number-density radius and gradient tried (docs/theory.md, "
                     "\"Why a source term oscillates\"); choose another kernel, or source = \"standard\" with "
                     "source_relaxation = 0.2");
}

void read_sph(Reader& r, SphParams& p, int dimension) {
  for (const auto& k : sph_keys()) k.read(r, p, dimension);
}

}  // namespace ringflow::model_detail

namespace ringflow {

namespace {
template <class S>
std::string markdown(const std::vector<model_detail::KeySpec<S>>& keys) {
  std::string out = "| key | type | default | meaning |\n|---|---|---|---|\n";
  for (const auto& k : keys) out += "| `" + k.name + "` | " + k.type + " | " + k.default_text + " | " + k.meaning + " |\n";
  return out;
}
}  // namespace

std::vector<std::string> key_table_sections() { return {"simulation", "fluid", "mps", "sph"}; }

std::string key_table_markdown(const std::string& section) {
  if (section == "simulation") return markdown(model_detail::simulation_keys());
  if (section == "fluid") return markdown(model_detail::fluid_keys());
  if (section == "mps") return markdown(model_detail::mps_keys());
  if (section == "sph") return markdown(model_detail::sph_keys());
  throw std::invalid_argument("no key table for [" + section + "]");
}

}  // namespace ringflow
