#pragma once
// The validation of a finished run against reference data: the surge front against Martin &
// Moyce (1952) and the pressure probes against their noise and hydrostatics (summary.json's
// "validation" block).
#include <optional>
#include <vector>

#include "io/reference_data.hpp"
#include "io/text_output.hpp"
#include "sim/simulation.hpp"

namespace ringflow {

// Martin & Moyce (1952), Table 2 (n^2 = 2, a = 2.25 in): the comparison stops at Z = 3.9, before
// the front of the shipped tanks (4 column widths long) reaches the far wall.
inline constexpr Real kMartinMoyceZMax = 3.9;
// The time shift in T = t sqrt(2g/L) customary for this table (the experiment's gate opening is
// not instantaneous): +0.175, as used by Lethe's dam-break validation.
inline constexpr Real kMartinMoyceTimeShift = 0.175;

// The reference data of the surge-front probes, one per probe (empty without a reference); read
// before the run so that a broken file is an input error before anything is written.
std::vector<ReferenceSeries> read_references(const ProbeSet& probes);

// The block, or nothing when the scene has no probe with reference data or statistics.
std::optional<Json> validation_block(const Simulation& sim, const std::vector<ReferenceSeries>& references);

}  // namespace ringflow
