#pragma once
// The fuzz targets' bodies, shared by the libFuzzer programs (tests/fuzz/fuzz_*.cpp, `make fuzz`)
// and by the regression tests that replay tests/fuzz/<target>/ in the ordinary test suite. Bad
// input must end in InputError (exit 2 with `FILE: KEY: reason`); any other exception, a crash or
// a sanitizer report is a finding.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "core/types.hpp"
#include "model/overrides.hpp"
#include "model/scene.hpp"

namespace ringflow::fuzz {

struct Finding : std::runtime_error {
  using std::runtime_error::runtime_error;
};

template <class F>
void expect_input_error_only(const char* what, F&& f) {
  try {
    f();
  } catch (const InputError&) {
  } catch (const std::exception& e) {
    throw Finding(std::string(what) + ": not an InputError: " + e.what());
  }
}

// A scene file's text: parsed, validated and written back resolved.
inline void scene_text(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  expect_input_error_only("scene", [&] {
    const Scene s = parse_scene_text(text, "fuzz/scene.toml");
    (void)resolved_scene_toml(s);
  });
}

// `--set` assignments: the first line is the assignment, the rest a scene it applies to.
inline void override_text(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto newline = text.find('\n');
  const std::string assignment = text.substr(0, newline);
  const std::string scene = newline == std::string::npos ? std::string() : text.substr(newline + 1);
  expect_input_error_only("--set", [&] {
    const Scene s = parse_scene_text(scene, "fuzz/scene.toml", {assignment});
    (void)resolved_scene_toml(s);
  });
}

}  // namespace ringflow::fuzz
