#include "model/overrides.hpp"

#include <algorithm>
#include <cctype>
#include <optional>
#include <vector>

#include "core/types.hpp"

namespace ringflow {

namespace {
struct Segment {
  std::string key;
  std::optional<std::size_t> index;
};

std::vector<Segment> parse_path(const std::string& path, const std::string& file, const std::string& full) {
  std::vector<Segment> segments;
  std::size_t pos = 0;
  while (pos <= path.size()) {
    const std::size_t dot = path.find('.', pos);
    std::string part = path.substr(pos, dot == std::string::npos ? std::string::npos : dot - pos);
    Segment seg;
    const std::size_t bracket = part.find('[');
    if (bracket != std::string::npos) {
      if (part.back() != ']') throw InputError(file, full, "malformed index in --set key (use name[i])");
      const std::string digits = part.substr(bracket + 1, part.size() - bracket - 2);
      if (digits.empty() || !std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c); }))
        throw InputError(file, full, "malformed index in --set key (use name[i])");
      // At most 9 digits: no scene has a billion tables, and stoul would overflow past 20.
      if (digits.size() > 9) throw InputError(file, full, "index " + digits + " in --set key is out of range");
      seg.index = std::stoul(digits);
      part = part.substr(0, bracket);
    }
    if (part.empty()) throw InputError(file, full, "empty name in --set key");
    seg.key = part;
    segments.push_back(seg);
    if (dot == std::string::npos) break;
    pos = dot + 1;
  }
  return segments;
}

// A TOML value from the command line; a bare word that is not TOML is taken as a string.
toml::table parse_value(const std::string& value) {
  try {
    return toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    toml::table t;
    t.insert("v", value);
    return t;
  }
}
}  // namespace

void apply_override(toml::table& root, const std::string& assignment, const std::string& file) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(file, assignment, "--set expects KEY=VALUE");
  const std::string path = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  const auto segments = parse_path(path, file, path);
  toml::table parsed = parse_value(value);
  toml::node& new_value = *parsed.get("v");

  toml::table* table = &root;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    const Segment& seg = segments[s];
    const bool last = s + 1 == segments.size();
    if (seg.index) {
      toml::array* arr = table->get_as<toml::array>(seg.key);
      if (!arr) throw InputError(file, path, "'" + seg.key + "' is not an array in the scene");
      if (*seg.index >= arr->size())
        throw InputError(file, path, "index " + std::to_string(*seg.index) + " out of range (" + seg.key + " has " +
                                         std::to_string(arr->size()) + " entries)");
      toml::node& elem = *arr->get(*seg.index);
      if (last) {
        new_value.visit([&](auto&& v) { arr->replace(arr->begin() + static_cast<std::ptrdiff_t>(*seg.index), v); });
        return;
      }
      table = elem.as_table();
      if (!table) throw InputError(file, path, "'" + seg.key + "[" + std::to_string(*seg.index) + "]' is not a table");
      continue;
    }
    if (last) {
      new_value.visit([&](auto&& v) { table->insert_or_assign(seg.key, v); });
      return;
    }
    toml::node* next = table->get(seg.key);
    if (!next) {
      table->insert(seg.key, toml::table{});
      next = table->get(seg.key);
    }
    table = next->as_table();
    if (!table) throw InputError(file, path, "'" + seg.key + "' is not a table");
  }
}

}  // namespace ringflow
