#include "geometry/voxelise.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "geometry/distance.hpp"
#include "geometry/inside.hpp"

namespace ringflow::geometry {

Role parse_role(const std::string& role) {
  if (const auto r = choice_from_name<Role>(role)) return *r;
  throw std::invalid_argument("unknown role '" + role + "' (expected solid or container)");
}

std::string VoxelOptions::key() const {
  std::ostringstream os;
  os << std::setprecision(17) << "spacing=" << spacing << " dimension=" << dimension << " radius=" << radius
     << " role=" << name_of(role) << " fill=" << (fill ? 1 : 0);
  return os.str();
}

namespace {
constexpr long kBlock = 4;  // lattice points per block edge for the near-surface test

Real margin_for(const VoxelOptions& o) { return o.role == Role::Container ? o.layer_depth() + o.spacing : 0.0; }
}  // namespace

double estimate_bytes(const MeshReport& report, const VoxelOptions& o, double* particles) {
  const Real l0 = o.spacing, margin = margin_for(o);
  double points = 1.0, rows = 1.0;
  for (int a = 0; a < o.dimension; ++a) {
    const double n = std::floor((report.max[a] - report.min[a] + 2.0 * margin) / l0) + 1.0;
    points *= n;
    if (a > 0) rows *= n;
  }
  const double cell = o.dimension == 3 ? l0 * l0 * l0 : l0 * l0;
  const double shell = o.dimension == 3 ? report.area * o.layer_depth() / cell : points;  // 2D: bounded by the plane
  const double volume = std::abs(report.volume) / cell;
  double expected = o.role == Role::Solid ? std::min(shell, volume) : shell + (o.fill ? volume : 0.0);
  expected = std::min(1.2 * expected, points);
  if (particles) *particles = expected;
  // Per particle: the position and kind while voxelising (twice: per thread and merged) and a
  // ParticleSet plus the writer's buffers for the output (~200 bytes). Per row: the CSR offset and
  // about two crossings of 32 bytes while sorting. Per block: one flag.
  return expected * 250.0 + rows * (8.0 + 2.0 * 32.0) + points / static_cast<double>(kBlock * kBlock * kBlock);
}

double memory_available(const VoxelOptions& o) {
  if (o.memory_limit_bytes > 0.0) return o.memory_limit_bytes;
  if (const char* env = std::getenv("RINGFLOW_MEMORY_LIMIT")) {
    char* end = nullptr;
    const double v = std::strtod(env, &end);
    if (end != env && v > 0.0) return v;
  }
  std::ifstream in("/proc/meminfo");
  std::string name;
  double kb = 0.0;
  std::string unit;
  while (in >> name >> kb >> unit)
    if (name == "MemAvailable:") return kb * 1024.0;
  return 8.0 * 1024.0 * 1024.0 * 1024.0;  // unknown: assume 8 GiB
}

Voxels voxelise(const TriangleMesh& mesh, const MeshReport& report, const VoxelOptions& o, const std::string& file,
                const std::string& key) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(o.spacing > 0.0)) throw InputError(file, "spacing", "must be positive");
  if (!(o.radius >= 1.0)) throw InputError(file, "radius", "must be at least 1 (spacings)");
  if (o.dimension != 2 && o.dimension != 3) throw InputError(file, "dimension", "must be 2 or 3");
  if (o.fill && o.role != Role::Container) throw InputError(file, "fill", "only a container can be filled");
  require_closed(report, file, key);
  if (o.dimension == 2 && !(report.min[2] <= 0.0 && report.max[2] >= 0.0)) {
    std::ostringstream os;
    os << std::setprecision(6) << "the 2D slice misses the mesh: after laying the slice plane into z = 0 the mesh spans z = "
       << report.min[2] << " .. " << report.max[2] << " m";
    throw InputError(file, key, os.str());
  }

  Voxels out;
  VoxelStats& st = out.stats;
  double expected = 0.0;
  st.estimate_bytes = estimate_bytes(report, o, &expected);
  const double available = memory_available(o);
  if (st.estimate_bytes > available) {
    std::ostringstream os;
    os << std::setprecision(3) << "the voxelisation at spacing " << o.spacing << " m would need about "
       << st.estimate_bytes / (1024.0 * 1024.0) << " MiB (about " << expected << " particles) but only "
       << available / (1024.0 * 1024.0) << " MiB of memory are available; use a coarser spacing";
    throw InputError(file, key, os.str());
  }

  const Real l0 = o.spacing, D = o.layer_depth();
  const Lattice L = lattice_covering(report.min, report.max, l0, o.dimension, margin_for(o));
  st.lattice_points = L.points();
  st.rows = L.rows();
  st.winding = report.oriented;
  if (L.points() == 0) {
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  }
  const RowCrossings crossings(mesh, L, st.winding);
  st.crossings = crossings.crossings();
  const SurfaceDistance distance(mesh);

  // Blocks of kBlock^d lattice points: a block can hold a point within D of the surface only if
  // the distance from its centre is below D + its half diagonal.
  const long bz_size = o.dimension == 3 ? kBlock : 1;
  const long nbx = (L.n[0] + kBlock - 1) / kBlock, nby = (L.n[1] + kBlock - 1) / kBlock,
             nbz = (L.n[2] + bz_size - 1) / bz_size;
  const std::size_t blocks = static_cast<std::size_t>(nbx * nby * nbz);
  st.blocks = blocks;
  std::vector<std::uint8_t> near(blocks, 0);
#pragma omp parallel for schedule(dynamic, 64)
  for (std::size_t b = 0; b < blocks; ++b) {
    const long bi = static_cast<long>(b) % nbx, bj = (static_cast<long>(b) / nbx) % nby,
               bk = static_cast<long>(b) / (nbx * nby);
    const long first[3] = {bi * kBlock, bj * kBlock, bk * bz_size};
    const long last[3] = {std::min(first[0] + kBlock, L.n[0]) - 1, std::min(first[1] + kBlock, L.n[1]) - 1,
                          std::min(first[2] + bz_size, L.n[2]) - 1};
    Vec3 c;
    Real half_diag2 = 0.0;
    for (int a = 0; a < 3; ++a) {
      c[a] = 0.5 * (L.coordinate(a, first[a]) + L.coordinate(a, last[a]));
      const Real h = 0.5 * static_cast<Real>(last[a] - first[a]) * l0;
      half_diag2 += h * h;
    }
    near[b] = distance.distance(c) < D + std::sqrt(half_diag2) + 1e-9 * l0;
  }
  for (auto f : near) st.near_blocks += f;

  const int threads = omp_get_max_threads();
  std::vector<std::vector<Vec3>> pos(static_cast<std::size_t>(threads));
  std::vector<std::vector<std::uint8_t>> kind(static_cast<std::size_t>(threads));
  std::vector<std::size_t> queries(static_cast<std::size_t>(threads), 0);
  const std::size_t rows = L.rows();
#pragma omp parallel
  {
    const auto tid = static_cast<std::size_t>(omp_get_thread_num());
    std::vector<std::uint8_t> inside;
#pragma omp for schedule(static)
    for (std::size_t row = 0; row < rows; ++row) {  // static: thread t holds a contiguous run of rows
      const long j = static_cast<long>(row) % L.n[1], k = static_cast<long>(row) / L.n[1];
      crossings.classify_row(row, inside);
      const std::size_t block_row = static_cast<std::size_t>(j / kBlock + nby * (k / bz_size)) * static_cast<std::size_t>(nbx);
      for (long i = 0; i < L.n[0]; ++i) {
        const bool in = inside[static_cast<std::size_t>(i)] != 0;
        const Vec3 p{L.coordinate(0, i), L.coordinate(1, j), L.coordinate(2, k)};
        if (o.role == Role::Container && in) {
          if (o.fill) {
            pos[tid].push_back(p);
            kind[tid].push_back(static_cast<std::uint8_t>(ParticleKind::Fluid));
          }
          continue;
        }
        if (o.role == Role::Solid && !in) continue;
        if (!near[block_row + static_cast<std::size_t>(i / kBlock)]) continue;
        ++queries[tid];
        const Real d = distance.distance(p);
        if (d >= D) continue;
        pos[tid].push_back(p);
        kind[tid].push_back(static_cast<std::uint8_t>(d < l0 ? ParticleKind::Wall : ParticleKind::Dummy));
      }
    }
  }
  std::size_t total = 0;
  for (const auto& v : pos) total += v.size();
  out.position.reserve(total);
  out.kind.reserve(total);
  for (std::size_t t = 0; t < pos.size(); ++t) {
    out.position.insert(out.position.end(), pos[t].begin(), pos[t].end());
    out.kind.insert(out.kind.end(), kind[t].begin(), kind[t].end());
    st.distance_queries += queries[t];
  }
  for (auto k : out.kind) {
    if (k == static_cast<std::uint8_t>(ParticleKind::Fluid)) ++st.fluid;
    else if (k == static_cast<std::uint8_t>(ParticleKind::Wall)) ++st.wall;
    else ++st.dummy;
  }
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

void append_to(const Voxels& voxels, ParticleSet& ps, std::int32_t body) {
  ps.reserve(ps.size() + voxels.size());
  for (std::size_t i = 0; i < voxels.size(); ++i) ps.add(voxels.position[i], static_cast<ParticleKind>(voxels.kind[i]), body);
}

}  // namespace ringflow::geometry
