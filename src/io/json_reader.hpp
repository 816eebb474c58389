#pragma once
// Reads JSON text (summary.json) into a toml::table, so that one lookup API (toml++'s at_path)
// serves both the scene files and the run summaries. null values are left out.
#include <filesystem>
#include <string>
#include <toml++/toml.h>

namespace ringflow {

// Throws std::runtime_error naming the offset of the first malformed character.
toml::table parse_json_object(const std::string& text);
// The JSON object in a file; throws std::runtime_error naming the file.
toml::table read_json_file(const std::filesystem::path& file);

}  // namespace ringflow
