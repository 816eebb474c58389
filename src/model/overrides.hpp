#pragma once
// --set KEY=VALUE: KEY is a dotted path with [i] for the i-th table of an array of tables
// (simulation.spacing, fluid_region[0].max); VALUE is a TOML value, a bare word is a string.
#include <string>
#include <toml++/toml.h>

namespace ringflow {

// Throws InputError(file, KEY, reason) when the override cannot be applied.
void apply_override(toml::table& root, const std::string& assignment, const std::string& file_label);

}  // namespace ringflow
