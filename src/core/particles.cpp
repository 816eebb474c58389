#include "core/particles.hpp"

#include <algorithm>

#include "core/state_archive.hpp"

namespace ringflow {

void ParticleSet::reserve(std::size_t count) {
  for (auto* v : real_columns()) v->reserve(count);
  kind.reserve(count);
  free_surface.reserve(count);
  id.reserve(count);
  body.reserve(count);
}

void ParticleSet::add(const Vec3& position, ParticleKind k, std::int32_t body_index) {
  x.push_back(position[0]);
  y.push_back(position[1]);
  z.push_back(position[2]);
  for (auto* v : {&vx, &vy, &vz, &p, &n, &n_prev, &n_prev2, &rho, &rho_prev, &vx_prev, &vy_prev, &vz_prev}) v->push_back(0.0);
  qx.push_back(position[0]);
  qy.push_back(position[1]);
  qz.push_back(position[2]);
  kind.push_back(static_cast<std::uint8_t>(k));
  free_surface.push_back(0);
  id.push_back(next_id_++);
  body.push_back(body_index);
  ++layout_;
}

std::size_t ParticleSet::count(ParticleKind k) const {
  const auto code = static_cast<std::uint8_t>(k);
  return static_cast<std::size_t>(std::count(kind.begin(), kind.end(), code));
}

namespace {
template <class T, class Scratch>
void permute_column(std::vector<T>& column, const std::vector<std::uint32_t>& order, Scratch& scratch) {
  const std::size_t count = order.size();
  scratch.resize(count);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < count; ++i) scratch[i] = static_cast<typename Scratch::value_type>(column[order[i]]);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < count; ++i) column[i] = static_cast<T>(scratch[i]);
}
}  // namespace

void ParticleSet::permute(const std::vector<std::uint32_t>& order) {
  for (auto* v : real_columns()) permute_column(*v, order, scratch_real_);
  // Small integer columns go through the 32-bit scratch buffer (values fit exactly).
  permute_column(kind, order, scratch_u32_);
  permute_column(free_surface, order, scratch_u32_);
  permute_column(id, order, scratch_u32_);
  permute_column(body, order, scratch_u32_);
  ++layout_;
}

void ParticleSet::assign_state(const ParticleSet& o) {
  auto mine = real_columns();
  const auto theirs = o.real_columns();
  for (std::size_t c = 0; c < mine.size(); ++c) *mine[c] = *theirs[c];
  kind = o.kind; free_surface = o.free_surface;
  id = o.id; body = o.body;
  next_id_ = o.next_id_;
  ++layout_;
}

void ParticleSet::size_like(const ParticleSet& o) {
  const std::size_t count = o.size();
  for (auto* v : real_columns()) v->resize(count);
  kind.resize(count);
  free_surface.resize(count);
  id.resize(count);
  body.resize(count);
  next_id_ = o.next_id_;
  ++layout_;
}

void ParticleSet::copy_range(const ParticleSet& o, std::size_t first, std::size_t last, ColumnSet columns) {
  auto mine = real_columns();
  const auto theirs = o.real_columns();
  const auto a = static_cast<std::ptrdiff_t>(first), b = static_cast<std::ptrdiff_t>(last);
  for (std::size_t c = 0; c < mine.size(); ++c)
    if ((columns >> c) & 1u) std::copy(theirs[c]->begin() + a, theirs[c]->begin() + b, mine[c]->begin() + a);
  if (has_column(columns, Column::Kind)) std::copy(o.kind.begin() + a, o.kind.begin() + b, kind.begin() + a);
  if (has_column(columns, Column::FreeSurface))
    std::copy(o.free_surface.begin() + a, o.free_surface.begin() + b, free_surface.begin() + a);
  if (has_column(columns, Column::Id)) std::copy(o.id.begin() + a, o.id.begin() + b, id.begin() + a);
  if (has_column(columns, Column::Body)) std::copy(o.body.begin() + a, o.body.begin() + b, body.begin() + a);
}

std::size_t ParticleSet::remove_flagged(const std::vector<std::uint8_t>& flag) {
  std::size_t kept = 0;
  const std::size_t count = size();
  const auto columns = real_columns();
  for (std::size_t i = 0; i < count; ++i) {
    if (flag[i]) continue;
    if (kept != i) {
      for (auto* v : columns) (*v)[kept] = (*v)[i];
      kind[kept] = kind[i]; free_surface[kept] = free_surface[i];
      id[kept] = id[i]; body[kept] = body[i];
    }
    ++kept;
  }
  const std::size_t removed = count - kept;
  for (auto* v : columns) v->resize(kept);
  kind.resize(kept);
  free_surface.resize(kept);
  id.resize(kept);
  body.resize(kept);
  ++layout_;
  return removed;
}

namespace {
constexpr const char* kRealColumnNames[18] = {"x", "y", "z", "vx", "vy", "vz", "p", "n", "n_prev", "n_prev2",
                                              "rho", "rho_prev", "vx_prev", "vy_prev", "vz_prev", "qx", "qy", "qz"};
}  // namespace

void ParticleSet::save(StateArchive& archive, const std::string& prefix) const {
  const auto columns = real_columns();
  for (std::size_t c = 0; c < columns.size(); ++c) archive.put(prefix + kRealColumnNames[c], *columns[c]);
  archive.put(prefix + "kind", kind);
  archive.put(prefix + "free_surface", free_surface);
  archive.put(prefix + "id", id);
  archive.put(prefix + "body", body);
  archive.put(prefix + "next_id", static_cast<std::int64_t>(next_id_));
}

void ParticleSet::restore(const StateArchive& archive, const std::string& prefix) {
  const std::size_t count = archive.array<std::uint32_t>(prefix + "id").size();
  auto columns = real_columns();
  for (std::size_t c = 0; c < columns.size(); ++c) *columns[c] = archive.array<Real>(prefix + kRealColumnNames[c], count);
  kind = archive.array<std::uint8_t>(prefix + "kind", count);
  free_surface = archive.array<std::uint8_t>(prefix + "free_surface", count);
  id = archive.array<std::uint32_t>(prefix + "id", count);
  body = archive.array<std::int32_t>(prefix + "body", count);
  next_id_ = static_cast<std::uint32_t>(archive.integer(prefix + "next_id"));
  ++layout_;
}

}  // namespace ringflow
