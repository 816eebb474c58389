// The ringflow command line (README.md: Running cases; `ringflow --help`).
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <optional>
#include <sstream>
#include <exception>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "core/types.hpp"
#include "core/bodies.hpp"
#include "geometry/body_guard.hpp"
#include "geometry/mesh.hpp"
#include "geometry/pump.hpp"
#include "geometry/scene_meshes.hpp"
#include "geometry/voxel_cache.hpp"
#include "geometry/voxelise.hpp"
#include "io/hdf5_writer.hpp"
#include "model/scene.hpp"
#include "rigid/rigid_world.hpp"
#include "sim/runner.hpp"
#include "sweep/sweep.hpp"

#ifdef RINGFLOW_WITH_MPI
#include <mpi.h>
#endif

namespace {

const char* kUsage =
    "usage:\n"
    "  ringflow run CASE.toml [--out DIR] [--set KEY=VALUE]... [--threads N] [--quiet] [--print-pipeline]\n"
    "               [--restart DIR] [--checkpoint-interval SECONDS]\n"
    "      --print-pipeline: validate the scene, print its particle counts and stages, run nothing\n"
    "      --restart DIR: continue the run in DIR from its checkpoint.h5 (same scene; end_time may change)\n"
    "      --checkpoint-interval: wall-clock seconds between checkpoints (default 600; 0: at the end only)\n"
    "  ringflow voxelise MESH.(stl|obj) --spacing H [--units m|cm|mm|in] [--scale S] [--role solid|container]\n"
    "                  [--dimension 2|3] [--radius R] [--fill inside|none] [--out FILE.h5]\n"
    "                  [--translate X,Y,Z] [--rotate-axis X,Y,Z --rotate-angle DEG] [--cache-dir DIR] [--no-cache]\n"
    "                  [--slice-normal X,Y,Z] [--slice-offset O] [--memory-limit BYTES] [--threads N]\n"
    "      writes the wall/dummy (and fill) particles of a closed mesh on the global lattice, prints the counts;\n"
    "      2D: the mesh cut by the plane normal . x = offset (default z = 0), laid into z = 0\n"
    "  ringflow pump-geometry [--blades N] [--eccentricity E] [--impeller-radius R] [--hub-radius R]\n"
    "                  [--casing-radius R] [--length L] [--blade-thickness T] [--blade-angle DEG]\n"
    "                  [--clearance C] --out DIR\n"
    "      writes DIR/impeller.stl and DIR/casing.stl (lengths in metres)\n"
    "  ringflow info FILE.h5\n"
    "  ringflow keys [simulation|fluid|mps|sph]\n"
    "      prints the key tables of the scene file's sections (Markdown, as in docs/scene-format.md)\n"
    "  ringflow --version | --help\n"
    "  ringflow sweep CASE.toml --vary KEY=[V1, V2, ...] [--vary ...] [--set KEY=VALUE]... [--zip] [--jobs N]\n"
    "                  [--cores N] [--retry-failed] [--no-plots] [--list] [--quiet] --out DIR\n"
    "      runs CASE at every combination of the --vary lists (--zip: the lists paired), each point in its own\n"
    "      folder under DIR, N points at once; run again, it skips the finished points; DIR/sweep.csv and plots;\n"
    "      --list: each point's state and whether a run would run it\n"
    "      Under mpirun each rank takes its share of the points. Exit 4 when a point failed (docs/sweep.md)\n"
    "exit codes: 0 ok, 2 bad input, 3 numerical failure, 130 interrupted, 1 other errors\n";

int usage_error(const std::string& message) {
  std::fprintf(stderr, "ringflow: %s\n%s", message.c_str(), kUsage);
  return 2;
}

int command_run(const std::vector<std::string>& args) {
  ringflow::RunOptions options;
  for (std::size_t k = 0; k < args.size(); ++k) {
    const std::string& a = args[k];
    auto value = [&](const char* flag) -> std::string {
      if (k + 1 >= args.size()) throw ringflow::InputError("(command line)", flag, "expects a value");
      return args[++k];
    };
    if (a == "--out") options.out_dir = value("--out");
    else if (a == "--set") options.overrides.push_back(value("--set"));
    else if (a.rfind("--set=", 0) == 0) options.overrides.push_back(a.substr(6));
    else if (a == "--threads") {
      const std::string v = value("--threads");
      try {
        std::size_t used = 0;
        options.threads = std::stoi(v, &used);
        if (used != v.size() || options.threads < 1) throw std::invalid_argument(v);
      } catch (const std::exception&) {
        throw ringflow::InputError("(command line)", "--threads", "expects a positive integer, got '" + v + "'");
      }
    } else if (a == "--quiet") options.quiet = true;
    else if (a == "--print-pipeline") options.print_pipeline = true;
    else if (a == "--restart") {
      options.restart = value("--restart");
      if (options.restart.empty()) throw ringflow::InputError("(command line)", "--restart", "expects a run's output folder");
    } else if (a == "--checkpoint-interval") {
      const std::string v = value("--checkpoint-interval");
      try {
        std::size_t used = 0;
        options.checkpoint_interval = std::stod(v, &used);
        if (used != v.size() || !(options.checkpoint_interval >= 0.0) || !std::isfinite(options.checkpoint_interval))
          throw std::invalid_argument(v);
      } catch (const std::exception&) {
        throw ringflow::InputError("(command line)", "--checkpoint-interval",
                                   "expects a number of seconds >= 0, got '" + v + "'");
      }
    } else if (!a.empty() && a[0] == '-') throw ringflow::InputError("(command line)", a, "unknown option");
    else if (options.scene.empty()) options.scene = a;
    else throw ringflow::InputError("(command line)", a, "unexpected argument (one scene file only)");
  }
  if (options.scene.empty()) return usage_error("run: missing the scene file");
  // shape = "mesh": the geometry library voxelises it; [[body]]: Bullet (src/rigid) moves the
  // bodies, FCL (geometry/) guards against penetration.
  options.modules.meshes = ringflow::geometry::scene_mesh_builder();
  options.modules.dynamics = ringflow::make_rigid_world;
  options.modules.guard = [](const ringflow::Scene& s) { return ringflow::geometry::make_penetration_guard(s); };
  options.modules.pump_meshes = [](const ringflow::Scene& s) {
    ringflow::geometry::ensure_pump_meshes(s.pump->design, s.pump->mesh_dir);
  };
  return ringflow::run_case(options);
}

int command_keys(const std::vector<std::string>& args) {
  std::vector<std::string> sections = ringflow::key_table_sections();
  if (args.size() > 1) return usage_error("keys: expects at most one section");
  if (args.size() == 1) {
    if (std::find(sections.begin(), sections.end(), args[0]) == sections.end())
      return usage_error("keys: no key table for \"" + args[0] + "\" (simulation, fluid, mps, sph)");
    sections = {args[0]};
  }
  for (std::size_t k = 0; k < sections.size(); ++k)
    std::printf("%s%s", k > 0 ? "\n" : "", ringflow::key_table_markdown(sections[k]).c_str());
  return 0;
}

int command_info(const std::vector<std::string>& args) {
  if (args.size() != 1) return usage_error("info: expects one FILE.h5");
  ringflow::ParticleFile f;
  try {
    f = ringflow::read_particle_file(args[0], false);
  } catch (const std::exception& e) {
    throw ringflow::InputError(args[0], "(file)", e.what());
  }
  std::printf("%s: method %s, %dD, spacing %g m, version %s, %zu frames\n", args[0].c_str(), f.method.c_str(),
              f.dimension, f.spacing, f.version.c_str(), f.frames.size());
  std::printf("%-8s %12s %10s %10s %10s %10s %10s\n", "frame", "time [s]", "step", "particles", "fluid", "wall", "dummy");
  for (const auto& fr : f.frames) {
    std::size_t counts[3] = {0, 0, 0};
    for (auto k : fr.kind)
      if (k < 3) ++counts[k];
    std::printf("%-8s %12.6f %10ld %10zu %10zu %10zu %10zu\n", fr.group.c_str(), fr.time, fr.step, fr.size(), counts[0],
                counts[1], counts[2]);
  }
  return 0;
}

ringflow::Real parse_real(const std::string& flag, const std::string& v) {
  try {
    std::size_t used = 0;
    const double x = std::stod(v, &used);
    if (used != v.size() || !std::isfinite(x)) throw std::invalid_argument(v);
    return x;
  } catch (const std::exception&) {
    throw ringflow::InputError("(command line)", flag, "expects a number, got '" + v + "'");
  }
}

int parse_int(const std::string& flag, const std::string& v) {
  try {
    std::size_t used = 0;
    const int x = std::stoi(v, &used);
    if (used != v.size()) throw std::invalid_argument(v);
    return x;
  } catch (const std::exception&) {
    throw ringflow::InputError("(command line)", flag, "expects an integer, got '" + v + "'");
  }
}

ringflow::Vec3 parse_vec3(const std::string& flag, const std::string& v) {
  ringflow::Vec3 out{0.0, 0.0, 0.0};
  std::size_t start = 0;
  std::string text = v;
  if (!text.empty() && text.front() == '[' && text.back() == ']') text = text.substr(1, text.size() - 2);
  for (int a = 0; a < 3; ++a) {
    const std::size_t comma = text.find(',', start);
    const bool last = comma == std::string::npos;
    if (last && a < 1) throw ringflow::InputError("(command line)", flag, "expects X,Y[,Z], got '" + v + "'");
    out[a] = parse_real(flag, text.substr(start, last ? std::string::npos : comma - start));
    if (last) break;
    start = comma + 1;
    if (a == 2) throw ringflow::InputError("(command line)", flag, "expects X,Y[,Z], got '" + v + "'");
  }
  return out;
}

void print_report(const std::string& file, const ringflow::geometry::ImportResult& imported,
                  const ringflow::geometry::MeshReport& r) {
  std::printf("%s: %s, %zu triangles (%zu in the file), %zu vertices\n", file.c_str(), imported.format.c_str(), r.triangles,
              imported.file_triangles, r.vertices);
  if (imported.degenerate_dropped > 0)
    std::fprintf(stderr, "%s: warning: dropped %zu degenerate triangles (zero area or repeated vertices)\n", file.c_str(),
                 imported.degenerate_dropped);
  std::printf("  bounding box [%.6g, %.6g, %.6g] .. [%.6g, %.6g, %.6g] m, volume %.6g m^3, area %.6g m^2\n", r.min[0],
              r.min[1], r.min[2], r.max[0], r.max[1], r.max[2], r.volume, r.area);
  std::printf("  closed: %s, consistently oriented: %s", r.closed ? "yes" : "no", r.oriented ? "yes" : "no");
  if (r.boundary_edges) std::printf(", %zu hole edges", r.boundary_edges);
  if (r.nonmanifold_edges) std::printf(", %zu non-manifold edges", r.nonmanifold_edges);
  if (r.flipped_edges) std::printf(", %zu edges with flipped neighbours", r.flipped_edges);
  if (r.closed && r.volume < 0.0) std::printf(" (normals point inwards)");
  std::printf("\n");
}

// `ringflow voxelise` options (see kUsage).
struct VoxeliseArgs {
  std::string mesh_file, out_file, units = "m";
  ringflow::geometry::Placement placement;
  ringflow::geometry::VoxelOptions options;
  ringflow::Real scale = 1.0;
  bool have_spacing = false, use_cache = true;
  std::filesystem::path cache_dir = ringflow::geometry::default_cache_dir();
  int threads = 0;
  ringflow::Vec3 slice_normal{0.0, 0.0, 1.0};
  ringflow::Real slice_offset = 0.0;
  bool sliced = false;
};

// Reads one option (and its value) at args[k]; throws InputError for a bad one.
void read_voxelise_option(const std::vector<std::string>& args, std::size_t& k, VoxeliseArgs& v) {
  namespace g = ringflow::geometry;
  const std::string& a = args[k];
  auto value = [&](const char* flag) -> std::string {
    if (k + 1 >= args.size()) throw ringflow::InputError("(command line)", flag, "expects a value");
    return args[++k];
  };
  auto& options = v.options;
  if (a == "--slice-normal") {
    v.slice_normal = parse_vec3(a, value("--slice-normal"));
    if (v.slice_normal[0] == 0.0 && v.slice_normal[1] == 0.0 && v.slice_normal[2] == 0.0)
      throw ringflow::InputError("(command line)", a, "must not be zero");
    v.sliced = true;
  } else if (a == "--slice-offset") {
    v.slice_offset = parse_real(a, value("--slice-offset"));
    v.sliced = true;
  } else if (a == "--spacing") {
    options.spacing = parse_real(a, value("--spacing"));
    if (!(options.spacing > 0.0)) throw ringflow::InputError("(command line)", a, "must be positive");
    v.have_spacing = true;
  } else if (a == "--units") {
    v.units = value("--units");
    try {
      (void)g::units_factor(v.units);
    } catch (const std::invalid_argument& e) {
      throw ringflow::InputError("(command line)", a, e.what());
    }
  } else if (a == "--scale") v.scale = parse_real(a, value("--scale"));
  else if (a == "--role") {
    try {
      options.role = g::parse_role(value("--role"));
    } catch (const std::invalid_argument& e) {
      throw ringflow::InputError("(command line)", a, e.what());
    }
  } else if (a == "--dimension") {
    options.dimension = parse_int(a, value("--dimension"));
    if (options.dimension != 2 && options.dimension != 3) throw ringflow::InputError("(command line)", a, "must be 2 or 3");
  } else if (a == "--radius") {
    options.radius = parse_real(a, value("--radius"));
    if (!(options.radius >= 1.0)) throw ringflow::InputError("(command line)", a, "must be at least 1 (spacings)");
  } else if (a == "--fill") {
    const std::string f = value("--fill");
    if (f == "inside") options.fill = true;
    else if (f == "none") options.fill = false;
    else throw ringflow::InputError("(command line)", a, "expects inside or none, got '" + f + "'");
  } else if (a == "--out") v.out_file = value("--out");
  else if (a == "--translate") v.placement.translate = parse_vec3(a, value("--translate"));
  else if (a == "--rotate-axis") v.placement.rotate_axis = parse_vec3(a, value("--rotate-axis"));
  else if (a == "--rotate-angle") v.placement.rotate_angle_deg = parse_real(a, value("--rotate-angle"));
  else if (a == "--cache-dir") v.cache_dir = value("--cache-dir");
  else if (a == "--no-cache") v.use_cache = false;
  else if (a == "--memory-limit") options.memory_limit_bytes = parse_real(a, value("--memory-limit"));
  else if (a == "--threads") {
    v.threads = parse_int(a, value("--threads"));
    if (v.threads < 1) throw ringflow::InputError("(command line)", a, "expects a positive integer");
  } else if (!a.empty() && a[0] == '-') throw ringflow::InputError("(command line)", a, "unknown option");
  else if (v.mesh_file.empty()) v.mesh_file = a;
  else throw ringflow::InputError("(command line)", a, "unexpected argument (one mesh file only)");
}

// The voxels of the mesh: from the cache when it holds them, else voxelised (and stored).
ringflow::geometry::Voxels voxels_of(const VoxeliseArgs& v, const ringflow::geometry::ImportResult& imported,
                                     const ringflow::geometry::MeshReport& report) {
  namespace g = ringflow::geometry;
  std::string key;
  std::optional<g::Voxels> voxels;
  if (v.use_cache) {
    key = g::cache_key(v.mesh_file, v.placement, v.options);
    if (v.options.dimension == 2) {
      std::ostringstream sk;
      sk << std::setprecision(17) << " slice=" << v.slice_normal[0] << "," << v.slice_normal[1] << "," << v.slice_normal[2]
         << ":" << v.slice_offset;
      key += sk.str();
    }
    voxels = g::cache_load(v.cache_dir, key);
  }
  if (!voxels) {
    voxels = g::voxelise(imported.mesh, report, v.options, v.mesh_file, "mesh");
    if (v.use_cache && !g::cache_store(v.cache_dir, key, *voxels, v.options))
      std::fprintf(stderr, "%s: warning: cannot write the voxel cache under %s\n", v.mesh_file.c_str(), v.cache_dir.c_str());
  }
  return std::move(*voxels);
}

int command_voxelise(const std::vector<std::string>& args) {
  namespace g = ringflow::geometry;
  VoxeliseArgs v;
  for (std::size_t k = 0; k < args.size(); ++k) read_voxelise_option(args, k, v);
  auto& options = v.options;
  if (v.mesh_file.empty()) return usage_error("voxelise: missing the mesh file");
  if (!v.have_spacing) throw ringflow::InputError("(command line)", "--spacing", "required option is missing");
  if (options.fill && options.role != ringflow::Role::Container)
    throw ringflow::InputError("(command line)", "--fill", "only a container (--role container) can be filled");
  if (v.sliced && options.dimension != 2)
    throw ringflow::InputError("(command line)", "--slice-normal", "a slice needs --dimension 2");
  if (v.threads > omp_get_num_procs()) {
    std::fprintf(stderr, "voxelise: warning: --threads %d is more than the %d cores here; using %d\n", v.threads,
                 omp_get_num_procs(), omp_get_num_procs());
    v.threads = omp_get_num_procs();
  }
  if (v.threads > 0) omp_set_num_threads(v.threads);
  v.placement.scale = g::units_factor(v.units) * v.scale;
  const std::string default_name = std::filesystem::path(v.mesh_file).stem().string() + "_voxels.h5";
  if (v.out_file.empty()) v.out_file = default_name;
  else if (std::filesystem::is_directory(v.out_file)) v.out_file = (std::filesystem::path(v.out_file) / default_name).string();

  auto imported = g::import_mesh(v.mesh_file, v.placement, "mesh");
  if (options.dimension == 2) g::lay_slice(imported.mesh, v.slice_normal, v.slice_offset);
  const auto report = g::analyse(imported.mesh);
  print_report(v.mesh_file, imported, report);
  g::require_closed(report, v.mesh_file, "mesh");

  const auto t0 = std::chrono::steady_clock::now();
  const g::Voxels voxels = voxels_of(v, imported, report);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& st = voxels.stats;
  std::printf("voxelised as %s at spacing %g m (%dD, radius %g, layers %.3g m deep)%s\n",
              std::string(ringflow::name_of(options.role)).c_str(), options.spacing, options.dimension, options.radius,
              options.layer_depth(), st.from_cache ? " from the cache" : "");
  if (!st.from_cache)
    std::printf("  lattice %zu points in %zu rows, %zu crossings (%s), %zu of %zu blocks near the surface, "
                "%zu distance queries, memory estimate %.1f MiB\n",
                st.lattice_points, st.rows, st.crossings, st.winding ? "winding number" : "parity", st.near_blocks,
                st.blocks, st.distance_queries, st.estimate_bytes / (1024.0 * 1024.0));
  std::printf("  particles %zu: fluid %zu, wall %zu, dummy %zu\n", voxels.size(), st.fluid, st.wall, st.dummy);
  std::printf("  time %.3f s%s\n", seconds, st.from_cache ? " (cache hit)" : "");
  std::ostringstream desc;
  desc << "# ringflow voxelise\nmesh = \"" << v.mesh_file << "\"\n# " << v.placement.key() << "\n# " << options.key() << "\n";
  g::write_voxels(v.out_file, voxels, options, desc.str());
  std::printf("  wrote %s\n", v.out_file.c_str());
  return 0;
}

int command_pump_geometry(const std::vector<std::string>& args) {
  namespace g = ringflow::geometry;
  g::PumpParams p;
  std::string out;
  for (std::size_t k = 0; k < args.size(); ++k) {
    const std::string& a = args[k];
    auto value = [&](const char* flag) -> std::string {
      if (k + 1 >= args.size()) throw ringflow::InputError("(command line)", flag, "expects a value");
      return args[++k];
    };
    if (a == "--blades") p.blades = parse_int(a, value("--blades"));
    else if (a == "--eccentricity") p.eccentricity = parse_real(a, value("--eccentricity"));
    else if (a == "--impeller-radius") p.impeller_radius = parse_real(a, value("--impeller-radius"));
    else if (a == "--hub-radius") p.hub_radius = parse_real(a, value("--hub-radius"));
    else if (a == "--casing-radius") p.casing_radius = parse_real(a, value("--casing-radius"));
    else if (a == "--length") p.length = parse_real(a, value("--length"));
    else if (a == "--blade-thickness") p.blade_thickness = parse_real(a, value("--blade-thickness"));
    else if (a == "--blade-angle") p.blade_angle = parse_real(a, value("--blade-angle"));
    else if (a == "--clearance") p.clearance = parse_real(a, value("--clearance"));
    else if (a == "--out") out = value("--out");
    else throw ringflow::InputError("(command line)", a, a[0] == '-' ? "unknown option" : "unexpected argument");
  }
  if (out.empty()) throw ringflow::InputError("(command line)", "--out", "required option is missing");
  try {
    g::validate(p);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    const auto colon = what.find(": ");
    throw ringflow::InputError("(command line)", what.substr(0, colon), what.substr(colon + 2));
  }
  g::write_pump_geometry(p, out);
  for (const char* name : {"impeller.stl", "casing.stl"}) {
    const auto file = (std::filesystem::path(out) / name).string();
    const auto imported = g::import_mesh(file, g::Placement{}, "mesh");
    print_report(file, imported, g::analyse(imported.mesh));
  }
  std::printf("pump: %d blades, eccentricity %g m, impeller radius %g m (hub %g m), casing radius %g m, length %g m, "
              "blade thickness %g m, blade angle %g deg, axial clearance %g m\n",
              p.blades, p.eccentricity, p.impeller_radius, p.hub_radius, p.casing_radius, p.length, p.blade_thickness,
              p.blade_angle, p.clearance);
  return 0;
}

// Under mpirun (the launcher's rank variables are set) a sweep spreads its points over the ranks;
// a plain start runs them all here, MPI untouched.
bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "SLURM_STEP_NUM_TASKS"})
    if (std::getenv(v)) return true;
  return false;
}

int command_sweep(const std::vector<std::string>& args) {
  namespace s = ringflow::sweep;
  std::filesystem::path scene;
  std::vector<std::string> fixed;
  std::vector<s::VariedKey> varied;
  s::SweepOptions o;
  bool zip = false;
  for (std::size_t k = 0; k < args.size(); ++k) {
    const std::string& a = args[k];
    auto value = [&](const char* flag) -> std::string {
      if (k + 1 >= args.size()) throw ringflow::InputError("(command line)", flag, "expects a value");
      return args[++k];
    };
    if (a == "--vary") varied.push_back(s::parse_vary(value("--vary")));
    else if (a.rfind("--vary=", 0) == 0) varied.push_back(s::parse_vary(a.substr(7)));
    else if (a == "--set") fixed.push_back(value("--set"));
    else if (a.rfind("--set=", 0) == 0) fixed.push_back(a.substr(6));
    else if (a == "--zip") zip = true;
    else if (a == "--jobs") {
      o.jobs = parse_int(a, value("--jobs"));
      if (o.jobs < 1) throw ringflow::InputError("(command line)", a, "expects a positive integer");
    } else if (a == "--cores") {
      o.cores = parse_int(a, value("--cores"));
      if (o.cores < 1) throw ringflow::InputError("(command line)", a, "expects a positive integer");
    } else if (a == "--out") o.out_dir = value("--out");
    else if (a == "--retry-failed") o.retry_failed = true;
    else if (a == "--no-plots") o.plots = false;
    else if (a == "--list") o.list_only = true;
    else if (a == "--quiet") o.quiet = true;
    else if (!a.empty() && a[0] == '-') throw ringflow::InputError("(command line)", a, "unknown option");
    else if (scene.empty()) scene = a;
    else throw ringflow::InputError("(command line)", a, "unexpected argument (one scene file only)");
  }
  if (scene.empty()) return usage_error("sweep: missing the scene file");
  if (o.out_dir.empty()) throw ringflow::InputError("(command line)", "--out", "required option is missing");
  if (!std::filesystem::exists(scene)) throw ringflow::InputError(scene.string(), "(file)", "cannot open the scene file");
  o.plan = s::make_plan(scene, fixed, varied, zip);
  // The fixed overrides must make a valid scene on their own terms: a typo in a --set key is the
  // sweep's bad input (exit 2, nothing written), not one failure per point.
  {
    bool any_valid = false;
    std::optional<ringflow::InputError> first_error;
    for (const auto& point : o.plan.points) {
      try {
        (void)ringflow::load_scene(scene, o.plan.overrides_of(point));
        any_valid = true;
        break;
      } catch (const ringflow::InputError& e) {
        if (!first_error) first_error = e;
      }
    }
    if (!any_valid) throw *first_error;  // no point is a valid scene: the first one's reason
  }
  o.executable = std::filesystem::canonical("/proc/self/exe");
  if (o.list_only) return s::run_sweep(o);  // reads the folder, writes nothing
  std::error_code ec;
  std::filesystem::create_directories(o.out_dir, ec);
  if (ec) throw std::runtime_error("cannot create the sweep folder " + o.out_dir.string() + ": " + ec.message());
#ifdef RINGFLOW_WITH_MPI
  if (launched_by_mpi()) {
    MPI_Init(nullptr, nullptr);
    MPI_Comm_rank(MPI_COMM_WORLD, &o.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &o.size);
    MPI_Comm node;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, o.rank, MPI_INFO_NULL, &node);
    MPI_Comm_size(node, &o.ranks_on_node);
    MPI_Comm_free(&node);
    o.barrier = [] { MPI_Barrier(MPI_COMM_WORLD); };
    o.reduce_max = [](int v) {
      int out = v;
      MPI_Allreduce(&v, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
      return out;
    };
    if (o.rank != 0) o.plots = false;
    int code = s::run_sweep(o);
    MPI_Bcast(&code, 1, MPI_INT, 0, MPI_COMM_WORLD);  // rank 0's verdict covers every point
    MPI_Finalize();
    return code;
  }
#else
  if (launched_by_mpi())
    throw ringflow::InputError("(command line)", "mpirun", "this ringflow is built without MPI (every rank would run every "
                               "point); install libopenmpi-dev and rebuild, or run the sweep without mpirun");
#endif
  return s::run_sweep(o);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) return usage_error("missing command");
  const std::string command = args[0];
  args.erase(args.begin());
  try {
    if (command == "--help" || command == "-h" || command == "help") {
      std::printf("%s", kUsage);
      return 0;
    }
    if (command == "--version") {
      std::printf("ringflow %s\n", RINGFLOW_VERSION);
      return 0;
    }
    // `ringflow COMMAND --help` (or -h anywhere among its arguments): the usage, exit 0.
    if (std::find_if(args.begin(), args.end(), [](const std::string& a) { return a == "--help" || a == "-h"; }) !=
        args.end()) {
      std::printf("%s", kUsage);
      return 0;
    }
    if (command == "run") return command_run(args);
    if (command == "info") return command_info(args);
    if (command == "keys") return command_keys(args);
    if (command == "voxelise") return command_voxelise(args);
    if (command == "pump-geometry") return command_pump_geometry(args);
    if (command == "sweep") return command_sweep(args);
    return usage_error("unknown command '" + command + "'");
  } catch (const ringflow::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ringflow: error: %s\n", e.what());
    return 1;
  }
}
