#include "io/reference_data.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace ringflow {

ReferenceSeries read_reference_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "(file)", "cannot open reference data");
  ReferenceSeries s;
  std::string line;
  bool header = false;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    const auto comma = line.find(',');
    if (comma == std::string::npos)
      throw InputError(path.string(), "line " + std::to_string(line_no), "expected two comma-separated columns");
    if (!header) {
      s.x_name = line.substr(0, comma);
      s.y_name = line.substr(comma + 1);
      header = true;
      continue;
    }
    try {
      s.x.push_back(std::stod(line.substr(0, comma)));
      s.y.push_back(std::stod(line.substr(comma + 1)));
    } catch (const std::exception&) {
      throw InputError(path.string(), "line " + std::to_string(line_no), "not a number");
    }
  }
  if (s.x.empty()) throw InputError(path.string(), "(file)", "no data rows");
  return s;
}

FrontComparison compare_surge_front(const ReferenceSeries& table, const std::vector<Real>& time,
                                    const std::vector<Real>& front, Real column_width, Real gravity, Real z_max,
                                    Real time_shift) {
  FrontComparison c;
  if (time.size() < 2) return c;
  const Real scale = std::sqrt(2.0 * gravity / column_width);  // T = t sqrt(2g/L)
  Real sum2 = 0.0;
  std::size_t k = 0;
  for (std::size_t p = 0; p < table.x.size(); ++p) {
    const Real z_exp = table.y[p];
    if (z_exp >= z_max) continue;
    const Real t = (table.x[p] - time_shift) / scale;
    if (t < time.front() || t > time.back()) continue;
    while (k + 1 < time.size() && time[k + 1] < t) ++k;
    const Real t0 = time[k], t1 = time[std::min(k + 1, time.size() - 1)];
    const Real f0 = front[k], f1 = front[std::min(k + 1, time.size() - 1)];
    const Real f = t1 > t0 ? f0 + (f1 - f0) * (t - t0) / (t1 - t0) : f0;
    const Real err = std::fabs(f / column_width - z_exp) / z_exp;
    sum2 += err * err;
    c.max = std::max(c.max, err);
    ++c.points;
  }
  if (c.points) c.rms = std::sqrt(sum2 / static_cast<Real>(c.points));
  return c;
}

}  // namespace ringflow
