#pragma once
// Running a scene through the runner in a temporary folder, and reading its time series.
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/runner.hpp"
#include "test_util.hpp"

namespace ringflow::test {

struct Series {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  std::size_t column(const std::string& name) const {
    for (std::size_t c = 0; c < names.size(); ++c)
      if (names[c] == name) return c;
    throw std::runtime_error("no column " + name);
  }
  double mean(const std::string& name, double t0, double t1) const {
    const auto c = column(name), t = column("time");
    double sum = 0;
    int k = 0;
    for (const auto& r : rows)
      if (r[t] >= t0 && r[t] <= t1) {
        sum += r[c];
        ++k;
      }
    return k ? sum / k : NAN;
  }
};

inline Series read_series(const std::filesystem::path& csv) {
  Series s;
  std::stringstream in(read_file(csv));
  std::string line;
  std::getline(in, line);
  std::stringstream header(line);
  for (std::string cell; std::getline(header, cell, ',');) s.names.push_back(cell);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) row.push_back(std::stod(cell));
    s.rows.push_back(row);
  }
  return s;
}

// The modules the runs of a test binary get (the core tests: none; the body tests: the
// executable's, see test_bodies.cpp).
inline Modules& case_modules() {
  static Modules modules;
  return modules;
}

struct CaseRun {
  std::filesystem::path dir, out;
  int code = -1;
  CaseRun(const std::string& name, const std::string& scene_text, const std::vector<std::string>& overrides = {}) {
    dir = temp_dir(name);
    out = dir / "out";
    write_file(dir / "case.toml", scene_text);
    RunOptions o;
    o.scene = dir / "case.toml";
    o.out_dir = out;
    o.overrides = overrides;
    o.quiet = true;
    o.modules = case_modules();
    code = run_case(o);
  }
  ~CaseRun() { std::filesystem::remove_all(dir); }
  Series series() const { return read_series(out / "timeseries.csv"); }
  std::string summary() const { return read_file(out / "summary.json"); }
  double summary_number(const std::string& key) const {
    const std::string s = summary();
    const auto pos = s.find("\"" + key + "\": ");
    if (pos == std::string::npos) throw std::runtime_error("no " + key);
    return std::stod(s.substr(pos + key.size() + 4));
  }
};
}  // namespace ringflow::test
