#pragma once
// A view of one TOML table for the scene parser: typed reads with defaults, "FILE: KEY: reason"
// errors, and a record of the keys read so that the unread ones are reported as unknown.
// Internal to model/.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "core/types.hpp"
#include "model/choices.hpp"

namespace ringflow::model_detail {

inline std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    default: return "a date/time";
  }
}

inline std::string join(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& i : items) s += (s.empty() ? "" : ", ") + ("\"" + i + "\"");
  return s;
}

// A view of one TOML table that remembers which keys were read, so that the unread ones can be
// reported as unknown.
class Reader {
 public:
  Reader(const toml::table& table, std::string prefix, std::string file)
      : table_(table), prefix_(std::move(prefix)), file_(std::move(file)) {}

  std::string key(const std::string& k) const { return prefix_.empty() ? k : prefix_ + "." + k; }
  [[noreturn]] void fail(const std::string& k, const std::string& reason) const { throw InputError(file_, key(k), reason); }
  // A note on a key that is accepted but has no effect: "FILE: KEY: reason" into the sink, if any.
  void note(const std::string& k, const std::string& reason) const {
    if (notes_) notes_->push_back(file_ + ": " + key(k) + ": " + reason);
  }
  void set_notes(std::vector<std::string>* notes) { notes_ = notes; }
  bool has(const std::string& k) {
    used_.insert(k);
    return table_.contains(k);
  }

  Real real(const std::string& k, std::optional<Real> fallback = std::nullopt) {
    const toml::node* n = get(k, fallback.has_value());
    if (!n) return *fallback;
    return to_real(*n, k);
  }
  std::optional<Real> optional_real(const std::string& k) {
    const toml::node* n = get(k, true);
    if (!n) return std::nullopt;
    return to_real(*n, k);
  }
  int integer(const std::string& k, std::optional<int> fallback = std::nullopt) {
    const toml::node* n = get(k, fallback.has_value());
    if (!n) return *fallback;
    if (!n->is_integer()) fail(k, "expected an integer, got " + type_name(*n));
    const auto v = n->as_integer()->get();
    if (v < INT32_MIN || v > INT32_MAX) fail(k, "integer out of range");
    return static_cast<int>(v);
  }
  bool boolean(const std::string& k, bool fallback) {
    const toml::node* n = get(k, true);
    if (!n) return fallback;
    if (!n->is_boolean()) fail(k, "expected true or false, got " + type_name(*n));
    return n->as_boolean()->get();
  }
  std::string string(const std::string& k, std::optional<std::string> fallback = std::nullopt) {
    const toml::node* n = get(k, fallback.has_value());
    if (!n) return *fallback;
    if (!n->is_string()) fail(k, "expected a string, got " + type_name(*n));
    return n->as_string()->get();
  }
  std::string choice(const std::string& k, const std::vector<std::string>& allowed,
                     std::optional<std::string> fallback = std::nullopt) {
    std::string v = string(k, fallback);
    if (std::find(allowed.begin(), allowed.end(), v) == allowed.end())
      fail(k, "\"" + v + "\" is not one of " + join(allowed));
    return v;
  }
  Vec3 vec(const std::string& k, int dimension, std::optional<Vec3> fallback = std::nullopt) {
    const toml::node* n = get(k, fallback.has_value());
    if (!n) return *fallback;
    const toml::array* a = n->as_array();
    if (!a) fail(k, "expected an array of " + std::to_string(dimension) + " numbers, got " + type_name(*n));
    if (static_cast<int>(a->size()) != dimension)
      fail(k, "expected " + std::to_string(dimension) + " components (dimension = " + std::to_string(dimension) +
                  "), got " + std::to_string(a->size()));
    Vec3 v{0.0, 0.0, 0.0};
    for (int i = 0; i < dimension; ++i) {
      const toml::node& e = *a->get(static_cast<std::size_t>(i));
      if (!e.is_number()) fail(k, "component " + std::to_string(i) + " is " + type_name(e) + ", expected a number");
      v[i] = e.value<double>().value();
      if (!std::isfinite(v[i])) fail(k, "component " + std::to_string(i) + " is not finite");
    }
    return v;
  }
  const toml::table* subtable(const std::string& k) {
    const toml::node* n = get(k, true);
    if (!n) return nullptr;
    if (!n->is_table()) fail(k, "expected a table, got " + type_name(*n));
    return n->as_table();
  }

  void finish() const {
    for (const auto& [k, v] : table_) {
      const std::string name(k.str());
      if (!used_.count(name)) fail(name, "unknown key");
    }
  }

 private:
  const toml::node* get(const std::string& k, bool optional) {
    used_.insert(k);
    const toml::node* n = table_.get(k);
    if (!n && !optional) fail(k, "required key is missing");
    return n;
  }
  Real to_real(const toml::node& n, const std::string& k) const {
    if (!n.is_number()) fail(k, "expected a number, got " + type_name(n));
    const Real v = n.value<double>().value();
    if (!std::isfinite(v)) fail(k, "value is not finite");
    return v;
  }

  const toml::table& table_;
  std::string prefix_;
  std::string file_;
  std::set<std::string> used_;
  std::vector<std::string>* notes_ = nullptr;
};

inline void require(bool ok, Reader& r, const std::string& k, const std::string& reason) {
  if (!ok) r.fail(k, reason);
}

inline const toml::array* array_of_tables(Reader& root, const toml::table& t, const std::string& k) {
  root.has(k);
  const toml::node* n = t.get(k);
  if (!n) return nullptr;
  const toml::array* a = n->as_array();
  if (!a || !a->is_array_of_tables()) root.fail(k, "expected an array of tables ([[" + k + "]])");
  return a;
}

// A choice among the names of an enum (all of them, or `allowed`); `hint` follows the list in
// the message for a name that is not allowed.
template <class E>
E choose(Reader& r, const std::string& k, std::optional<E> fallback = std::nullopt, std::vector<E> allowed = {},
         const std::string& hint = "") {
  if (allowed.empty())
    for (const auto& [v, n] : ChoiceNames<E>::names) allowed.push_back(v);
  std::vector<std::string> names;
  for (E v : allowed) names.emplace_back(name_of(v));
  const std::string v = fallback ? r.string(k, std::string(name_of(*fallback))) : r.string(k);
  for (E e : allowed)
    if (name_of(e) == v) return e;
  r.fail(k, "\"" + v + "\" is not one of " + join(names) + hint);
}

inline std::string str(std::string_view s) { return std::string(s); }

// A direction, normalised; zero is an error.
inline Vec3 unit_axis(Reader& r, const std::string& k, std::optional<Vec3> fallback) {
  Vec3 a = r.vec(k, 3, fallback);
  const Real n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  if (!(n > 0.0)) r.fail(k, "must not be zero");
  for (auto& c : a) c /= n;
  return a;
}

// The TOML array of the first `d` components.
inline toml::array vector_array(const Vec3& v, int d) {
  toml::array a;
  for (int i = 0; i < d; ++i) a.push_back(v[i]);
  return a;
}

}  // namespace ringflow::model_detail
