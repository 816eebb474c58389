#pragma once
// Named arrays of a run's state: what a checkpoint holds (io/checkpoint_file.hpp writes it as
// HDF5). Every piece with state that the next step reads (the particles, the method's history and
// neighbour list positions, the bodies, the probes' accumulators, the output schedule) saves into
// it under its own prefix and restores from it; a missing entry or a size that does not fit is a
// CheckpointError naming the entry.
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "core/types.hpp"

namespace ringflow {

class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class StateArchive {
 public:
  using Entry = std::variant<std::vector<double>, std::vector<std::int64_t>, std::vector<std::uint32_t>,
                             std::vector<std::int32_t>, std::vector<std::uint8_t>, std::string>;

  template <class T>
  void put(const std::string& name, const std::vector<T>& values) {
    entries_[name] = values;
  }
  void put(const std::string& name, double value) { entries_[name] = std::vector<double>{value}; }
  void put(const std::string& name, std::int64_t value) { entries_[name] = std::vector<std::int64_t>{value}; }
  void put(const std::string& name, const std::string& text) { entries_[name] = text; }
  void put(const std::string& name, const Vec3& v) { entries_[name] = std::vector<double>{v[0], v[1], v[2]}; }
  void put_entry(const std::string& name, Entry entry) { entries_[name] = std::move(entry); }

  bool has(const std::string& name) const { return entries_.count(name) > 0; }
  template <class T>
  const std::vector<T>& array(const std::string& name) const {
    const Entry& e = entry(name);
    if (const auto* v = std::get_if<std::vector<T>>(&e)) return *v;
    throw CheckpointError("checkpoint entry " + name + " has another type than expected");
  }
  // An array that must hold exactly `size` values.
  template <class T>
  const std::vector<T>& array(const std::string& name, std::size_t size) const {
    const auto& v = array<T>(name);
    if (v.size() != size)
      throw CheckpointError("checkpoint entry " + name + " holds " + std::to_string(v.size()) + " values, " +
                            std::to_string(size) + " expected");
    return v;
  }
  template <class T>
  void get(const std::string& name, std::vector<T>& out) const {
    out = array<T>(name);
  }
  double real(const std::string& name) const { return array<double>(name, 1)[0]; }
  std::int64_t integer(const std::string& name) const { return array<std::int64_t>(name, 1)[0]; }
  const std::string& text(const std::string& name) const {
    if (const auto* s = std::get_if<std::string>(&entry(name))) return *s;
    throw CheckpointError("checkpoint entry " + name + " is not text");
  }
  Vec3 vec3(const std::string& name) const {
    const auto& v = array<double>(name, 3);
    return {v[0], v[1], v[2]};
  }
  const std::map<std::string, Entry>& entries() const { return entries_; }
  std::size_t size() const { return entries_.size(); }

 private:
  const Entry& entry(const std::string& name) const {
    auto it = entries_.find(name);
    if (it == entries_.end()) throw CheckpointError("checkpoint has no entry " + name);
    return it->second;
  }
  std::map<std::string, Entry> entries_;
};

}  // namespace ringflow
