#pragma once
// The fluid's force on each body particle over a step: what the solvers' pair terms exert on the
// body particles (their reactions), written per particle and reduced into one BodyLoad per body
// by the coupling (sim/coupling.cpp), in slot order: the same loads at any thread count.
//
// A solver indexes the buffer at the start of its load passes (slots for the body particles, in
// particle order, with the body and the point the force acts at: body particles do not move
// within a step), adds each pair's reaction into its thread's own sums, and reduces the threads'
// sums in thread order at the end. A pair term that acts elsewhere than at the body particle adds
// its moment about the particle (add_moment).
#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/particles.hpp"

namespace ringflow {

struct BodyReactions {
  std::vector<std::int32_t> body;  // per slot: the body index
  std::vector<Real> x, y, z;       // per slot: where the force acts [m]
  std::vector<Real> fx, fy, fz;    // per slot: the force [N] (N/m in 2D)
  std::vector<Real> mx, my, mz;    // per slot: a moment about (x, y, z) on top [N m] (N m/m in 2D)
  std::size_t size() const { return body.size(); }
};

class ReactionBuffer {
 public:
  // Slots for the body particles of `ps` (none when `active` is false), their sums zeroed, for
  // up to `threads` threads.
  void index(const ParticleSet& ps, bool active, int threads) {
    if (!active && r_.body.empty()) return;  // a scene without bodies pays nothing here
    const std::size_t n = ps.size();
    slot_of_.assign(n, -1);
    id_.clear();
    r_.body.clear();
    r_.x.clear();
    r_.y.clear();
    r_.z.clear();
    if (active)
      for (std::size_t i = 0; i < n; ++i) {
        if (ps.body[i] < 0) continue;
        slot_of_[i] = static_cast<std::int32_t>(r_.body.size());
        id_.push_back(ps.id[i]);
        r_.body.push_back(ps.body[i]);
        r_.x.push_back(ps.x[i]);
        r_.y.push_back(ps.y[i]);
        r_.z.push_back(ps.z[i]);
      }
    const std::size_t slots = r_.body.size();
    r_.fx.assign(slots, 0.0);
    r_.fy.assign(slots, 0.0);
    r_.fz.assign(slots, 0.0);
    r_.mx.assign(slots, 0.0);
    r_.my.assign(slots, 0.0);
    r_.mz.assign(slots, 0.0);
    threads_ = threads > 0 ? threads : 1;
    sums_.assign(kStride * slots * static_cast<std::size_t>(threads_), 0.0);
  }
  bool empty() const { return r_.body.empty(); }
  // After the particles were reordered: slot(i) follows each particle (by its id) to its new index.
  void follow(const ParticleSet& ps) {
    if (r_.body.empty()) return;
    std::uint32_t max_id = 0;
    for (std::uint32_t id : id_) max_id = std::max(max_id, id);
    slot_by_id_.assign(static_cast<std::size_t>(max_id) + 1, -1);
    for (std::size_t k = 0; k < id_.size(); ++k) slot_by_id_[id_[k]] = static_cast<std::int32_t>(k);
    slot_of_.assign(ps.size(), -1);
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (ps.body[i] >= 0 && ps.id[i] <= max_id) slot_of_[i] = slot_by_id_[ps.id[i]];
  }
  // The slot of particle i (-1: not a body particle). Valid until the particles are reordered.
  std::int32_t slot(std::size_t i) const { return slot_of_[i]; }
  // The sums of one thread (kStride per slot: the force's x, y, z, then the moment's).
  static constexpr std::size_t kStride = 6;
  Real* thread_sums(int thread) { return sums_.data() + kStride * r_.body.size() * static_cast<std::size_t>(thread); }
  // Adds the threads' sums, in thread order, to the reactions and zeroes them.
  void reduce() {
    const std::size_t slots = r_.body.size();
    for (int t = 0; t < threads_; ++t) {
      Real* s = thread_sums(t);
      for (std::size_t k = 0; k < slots; ++k) {
        Real* sk = s + kStride * k;
        r_.fx[k] += sk[0];
        r_.fy[k] += sk[1];
        r_.fz[k] += sk[2];
        r_.mx[k] += sk[3];
        r_.my[k] += sk[4];
        r_.mz[k] += sk[5];
        for (std::size_t c = 0; c < kStride; ++c) sk[c] = 0.0;
      }
    }
  }
  // Adds a force straight to a slot (outside any parallel loop).
  void add(std::int32_t slot, Real fx, Real fy, Real fz) {
    r_.fx[static_cast<std::size_t>(slot)] += fx;
    r_.fy[static_cast<std::size_t>(slot)] += fy;
    r_.fz[static_cast<std::size_t>(slot)] += fz;
  }
  const BodyReactions& reactions() const { return r_; }

 private:
  BodyReactions r_;
  std::vector<std::int32_t> slot_of_, slot_by_id_;
  std::vector<std::uint32_t> id_;  // per slot: the particle's id
  std::vector<Real> sums_;
  int threads_ = 1;
};

// Adds force (fx, fy, fz) to slot k of a thread's sums.
inline void add_reaction(Real* sums, std::int32_t k, Real fx, Real fy, Real fz) {
  Real* s = sums + ReactionBuffer::kStride * static_cast<std::size_t>(k);
  s[0] += fx;
  s[1] += fy;
  s[2] += fz;
}
// Adds the moment (mx, my, mz) about the slot's particle to slot k of a thread's sums: a force
// added with add_reaction that acts at a point p instead has the moment (p - x_k) x f.
inline void add_moment(Real* sums, std::int32_t k, Real mx, Real my, Real mz) {
  Real* s = sums + ReactionBuffer::kStride * static_cast<std::size_t>(k) + 3;
  s[0] += mx;
  s[1] += my;
  s[2] += mz;
}

}  // namespace ringflow
