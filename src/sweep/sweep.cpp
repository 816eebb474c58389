#include "sweep/sweep.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "core/types.hpp"
#include "io/json_reader.hpp"
#include "io/text_output.hpp"

namespace ringflow::sweep {

namespace {

const char* kLabel = "(command line)";

// A TOML value as --set takes it, and as a folder name or a csv cell shows it.
// The shortest decimal that reads back as x, kept a TOML float (1.0, not 1).
std::string float_text(double x) {
  char buf[40];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  std::string out = buf;
  if (out.find_first_of(".eEn") == std::string::npos) out += ".0";
  return out;
}

std::string value_text(const toml::node& node) {
  std::ostringstream os;
  if (const auto* f = node.as_floating_point()) {
    os << float_text(f->get());
  } else if (const auto* a = node.as_array()) {
    os << "[";
    for (std::size_t k = 0; k < a->size(); ++k) os << (k ? ", " : "") << value_text(*a->get(k));
    os << "]";
  } else if (const auto* t = node.as_table()) {
    toml::table inline_copy = *t;
    inline_copy.is_inline(true);
    os << inline_copy;
  } else {
    node.visit([&](const auto& v) { os << v; });
  }
  return os.str();
}

std::string label_text(const toml::node& node) {
  if (const auto* s = node.as_string()) return s->get();
  return value_text(node);
}

// Folder-name form of "key=label": letters, digits and . + - = kept, anything else '-'.
std::string folder_part(const std::string& key, const std::string& label) {
  std::string out;
  for (char c : key + "=" + label) {
    const bool keep = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '+' || c == '-' || c == '=' || c == '_';
    if (c == '[' || c == ']') continue;
    out += keep ? c : '-';
  }
  // Collapse runs of '-' that the brackets and spaces of an array value leave.
  std::string collapsed;
  for (char c : out)
    if (!(c == '-' && !collapsed.empty() && collapsed.back() == '-')) collapsed += c;
  return collapsed;
}

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c == '\n' ? ' ' : c;
  }
  return out + "\"";
}

std::string number_cell(const toml::node* node) {
  if (node == nullptr) return "";
  std::optional<double> v;
  if (const auto* f = node->as_floating_point()) v = f->get();
  else if (const auto* i = node->as_integer()) v = static_cast<double>(i->get());
  if (!v) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.8g", *v);
  return buf;
}

}  // namespace

VariedKey parse_vary(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(kLabel, "--vary", "expects KEY=[V1, V2, ...], got '" + assignment + "'");
  VariedKey v;
  v.key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  toml::table doc;
  try {
    doc = toml::parse("v = " + text);
  } catch (const toml::parse_error& e) {
    throw InputError(kLabel, "--vary " + v.key, "expects a TOML array such as [1, 2, 3], got '" + text + "' (" +
                                                  std::string(e.description()) + ")");
  }
  const toml::array* values = doc["v"].as_array();
  if (values == nullptr)
    throw InputError(kLabel, "--vary " + v.key, "expects a TOML array such as [1, 2, 3], got '" + text + "'");
  if (values->empty()) throw InputError(kLabel, "--vary " + v.key, "the list of values is empty");
  for (const toml::node& node : *values) {
    v.values.push_back(value_text(node));
    v.labels.push_back(label_text(node));
  }
  std::set<std::string> seen;
  for (const auto& value : v.values)
    if (!seen.insert(value).second) throw InputError(kLabel, "--vary " + v.key, "the value " + value + " is listed twice");
  return v;
}

std::vector<std::string> SweepPoint::overrides() const {
  std::vector<std::string> out;
  for (const auto& [key, value] : values) out.push_back(key + "=" + value);
  return out;
}

std::vector<std::string> SweepPlan::overrides_of(const SweepPoint& point) const {
  std::vector<std::string> out = fixed;
  for (const auto& o : point.overrides()) out.push_back(o);
  return out;
}

SweepPlan make_plan(const std::filesystem::path& scene, std::vector<std::string> fixed, std::vector<VariedKey> varied,
                    bool zip) {
  if (varied.empty()) throw InputError(kLabel, "--vary", "a sweep needs at least one --vary KEY=[...]");
  std::set<std::string> keys;
  for (const auto& v : varied)
    if (!keys.insert(v.key).second) throw InputError(kLabel, "--vary " + v.key, "the key is varied twice");
  for (const auto& f : fixed) {
    const std::string key = f.substr(0, f.find('='));
    if (keys.count(key)) throw InputError(kLabel, "--set " + key, "the key is also varied (--vary)");
  }
  SweepPlan plan;
  plan.scene = scene;
  plan.fixed = std::move(fixed);
  plan.varied = std::move(varied);
  plan.zip = zip;
  std::size_t count = 1;
  if (zip) {
    count = plan.varied.front().values.size();
    for (const auto& v : plan.varied)
      if (v.values.size() != count)
        throw InputError(kLabel, "--zip", "the varied lists must be of one length (" + plan.varied.front().key + " has " +
                                               std::to_string(count) + ", " + v.key + " has " +
                                               std::to_string(v.values.size()) + ")");
  } else {
    for (const auto& v : plan.varied) count *= v.values.size();
  }
  for (std::size_t p = 0; p < count; ++p) {
    SweepPoint point;
    point.index = p;
    // Grid: mixed-radix digits of p, the last key fastest.
    std::vector<std::size_t> pick(plan.varied.size(), p);
    if (!zip) {
      std::size_t rest = p;
      for (std::size_t k = plan.varied.size(); k-- > 0;) {
        pick[k] = rest % plan.varied[k].values.size();
        rest /= plan.varied[k].values.size();
      }
    }
    std::string folder;
    for (std::size_t k = 0; k < plan.varied.size(); ++k) {
      const VariedKey& v = plan.varied[k];
      point.values.emplace_back(v.key, v.values[pick[k]]);
      point.labels.push_back(v.labels[pick[k]]);
      if (k > 0) folder += '_';
      folder += folder_part(v.key, v.labels[pick[k]]);
    }
    if (folder.size() > 200) {
      char index[32];
      std::snprintf(index, sizeof index, "%04zu_", p);
      folder = index + folder.substr(0, 195);
    }
    point.folder = folder;
    plan.points.push_back(std::move(point));
  }
  // Distinct values can sanitise to one folder name ("a b" and "a-b"): number them all then.
  std::set<std::string> folders;
  for (const auto& point : plan.points) folders.insert(point.folder);
  if (folders.size() != plan.points.size())
    for (auto& point : plan.points) {
      char index[32];
      std::snprintf(index, sizeof index, "%04zu_", point.index);
      point.folder = index + point.folder;
    }
  return plan;
}

std::string status_of_exit(int exit_code) {
  switch (exit_code) {
    case 0: return "ok";
    case 2: return "bad_input";
    case 3: return "unstable";
    case 130: return "interrupted";
    default: return "error";
  }
}

std::string scene_digest(const std::filesystem::path& scene) {
  std::ifstream in(scene, std::ios::binary);
  std::uint64_t h = 1469598103934665603ull;
  char c;
  while (in.get(c)) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

void write_record(const std::filesystem::path& folder, const PointRecord& r) {
  toml::table t;
  t.insert("status", r.status);
  t.insert("exit_code", r.exit_code);
  t.insert("message", r.message);
  t.insert("wall_time_s", r.wall_time_s);
  t.insert("scene_digest", r.scene_digest);
  toml::array overrides;
  for (const auto& o : r.overrides) overrides.push_back(o);
  t.insert("overrides", overrides);
  std::ostringstream os;
  os << "# ringflow sweep: how this point's run ended (read by a resumed sweep)\n" << t << "\n";
  write_text_atomically(folder / "sweep_point.toml", os.str());
}

bool read_record(const std::filesystem::path& folder, PointRecord& r) {
  const auto file = folder / "sweep_point.toml";
  if (!std::filesystem::exists(file)) return false;
  try {
    const toml::table t = toml::parse_file(file.string());
    r.status = t["status"].value_or(std::string());
    r.exit_code = static_cast<int>(t["exit_code"].value_or(std::int64_t{-1}));
    r.message = t["message"].value_or(std::string());
    r.wall_time_s = t["wall_time_s"].value_or(0.0);
    r.scene_digest = t["scene_digest"].value_or(std::string());
    r.overrides.clear();
    if (const auto* a = t["overrides"].as_array())
      for (const auto& o : *a) r.overrides.push_back(o.value_or(std::string()));
    return !r.status.empty();
  } catch (const toml::parse_error&) {
    return false;  // a damaged record counts as none: the point reruns
  }
}

bool needs_run(const SweepPoint& point, const SweepPlan& plan, const std::filesystem::path& out_dir,
               const std::string& digest, bool retry_failed) {
  PointRecord r;
  if (!read_record(out_dir / point.folder, r)) return true;
  if (r.overrides != plan.overrides_of(point) || r.scene_digest != digest) return true;
  if (r.status == "ok") return false;
  if (r.status == "interrupted") return true;
  return retry_failed;  // bad_input, unstable, error: recorded failures stay unless asked
}

const std::vector<std::string>& measure_columns() {
  static const std::vector<std::string> columns = {
      "status", "exit_code", "steps", "simulated_time", "wall_time_s", "fluid_particles", "particles",
      "particle_steps_per_s", "ring_fraction", "ring_inner_radius", "ring_offset", "cell_volume_min", "cell_volume_max",
      "cell_volume_range", "torque", "power", "power_number", "reynolds", "ring_formed_time", "front_rms",
      "front_rms_shifted", "front_third_rms", "front_third_rms_shifted", "penetration_corrections_per_step", "message",
      "folder"};
  return columns;
}

std::size_t write_sweep_csv(const SweepPlan& plan, const std::filesystem::path& out_dir) {
  std::ostringstream os;
  os << "point";
  for (const auto& v : plan.varied) os << "," << csv_cell(v.key);
  for (const auto& c : measure_columns()) os << "," << c;
  os << "\n";
  std::size_t rows = 0;
  for (const SweepPoint& point : plan.points) {
    const auto folder = out_dir / point.folder;
    PointRecord record;
    const bool has_record = read_record(folder, record);
    toml::table summary;
    const auto summary_file = folder / "summary.json";
    if (has_record && std::filesystem::exists(summary_file)) {
      try {
        summary = read_json_file(summary_file);
      } catch (const std::exception&) {
        summary = toml::table{};
      }
    }
    const toml::table* ring = nullptr;
    const toml::table* validation = summary["validation"].as_table();
    if (validation)
      for (const auto& [key, node] : *validation)
        if (key.str().rfind("water_ring:", 0) == 0 && node.is_table()) {
          ring = node.as_table();
          break;
        }
    auto top = [&](const char* path) { return number_cell(summary.at_path(path).node()); };
    auto ring_value = [&](const char* key) { return ring ? number_cell(ring->get(key)) : std::string(); };
    auto front = [&](const char* key) { return validation ? number_cell(validation->get(key)) : std::string(); };
    std::string particles;
    if (const auto* p = summary["particles"].as_table()) {
      double total = 0.0;
      for (const char* kind : {"fluid", "wall", "dummy"}) total += (*p)[kind].value_or(0.0);
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.0f", total);
      particles = buf;
    }
    std::string range;
    if (ring && ring->get("cell_volume_max") && ring->get("cell_volume_min")) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.8g",
                    (*ring)["cell_volume_max"].value_or(0.0) - (*ring)["cell_volume_min"].value_or(0.0));
      range = buf;
    }
    const std::map<std::string, std::string> cells = {
        {"status", has_record ? record.status : "not_run"},
        {"exit_code", has_record ? std::to_string(record.exit_code) : ""},
        {"steps", top("steps")},
        {"simulated_time", top("simulated_time")},
        {"wall_time_s", has_record ? number_cell(toml::value<double>(record.wall_time_s).as_floating_point()) : ""},
        {"fluid_particles", top("particles.fluid")},
        {"particles", particles},
        {"particle_steps_per_s", top("particle_steps_per_s")},
        {"ring_fraction", ring_value("ring_fraction")},
        {"ring_inner_radius", ring_value("inner_radius")},
        {"ring_offset", ring_value("offset")},
        {"cell_volume_min", ring_value("cell_volume_min")},
        {"cell_volume_max", ring_value("cell_volume_max")},
        {"cell_volume_range", range},
        {"torque", ring_value("torque")},
        {"power", ring_value("power")},
        {"power_number", ring_value("power_number")},
        {"reynolds", ring_value("reynolds")},
        {"ring_formed_time", ring_value("formed_time")},
        {"front_rms", front("martin_moyce_rms")},
        {"front_rms_shifted", front("martin_moyce_rms_shift_0.175")},
        {"front_third_rms", front("martin_moyce_third_rms")},
        {"front_third_rms_shifted", front("martin_moyce_third_rms_shift_0.175")},
        {"penetration_corrections_per_step", top("penetration_corrections_per_step")},
        {"message", has_record ? record.message : ""},
        {"folder", point.folder},
    };
    os << point.index;
    for (const auto& label : point.labels) os << "," << csv_cell(label);
    for (const auto& c : measure_columns()) os << "," << csv_cell(cells.at(c));
    os << "\n";
    ++rows;
  }
  write_text_atomically(out_dir / "sweep.csv", os.str());
  return rows;
}

}  // namespace ringflow::sweep
