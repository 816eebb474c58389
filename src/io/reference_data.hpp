#pragma once
// Two-column reference data (CSV with '#' provenance lines and a header row), e.g. the
// Martin & Moyce (1952) surge-front table copied into cases/data/.
#include <filesystem>
#include <string>
#include <vector>

#include "core/types.hpp"

namespace ringflow {

struct ReferenceSeries {
  std::string x_name, y_name;
  std::vector<Real> x, y;
};

ReferenceSeries read_reference_csv(const std::filesystem::path& path);  // throws InputError

// Martin & Moyce comparison: relative errors of Z = front/L at the tabulated T = t sqrt(2g/L)
// with Z below z_max (before the far wall), the simulation interpolated linearly in time.
// `time_shift` (in T) is added to the simulation's T (Lethe's +0.175); 0 = none.
struct FrontComparison {
  Real rms = 0.0, max = 0.0;
  std::size_t points = 0;
};
FrontComparison compare_surge_front(const ReferenceSeries& table, const std::vector<Real>& time,
                                    const std::vector<Real>& front, Real column_width, Real gravity, Real z_max,
                                    Real time_shift);

}  // namespace ringflow
