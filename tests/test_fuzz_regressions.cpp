// The fuzz targets' regression inputs (tests/fuzz/scene, tests/fuzz/override: what `make fuzz`
// found, once fixed, and hostile inputs written by hand) through the same bodies the fuzzers run
// (tests/fuzz/harness.hpp): each must end in an InputError or parse, never anything else.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "fuzz/harness.hpp"

namespace ringflow {
namespace {

const std::filesystem::path kFuzz = std::filesystem::path(RINGFLOW_SOURCE_DIR) / "tests" / "fuzz";

std::string bytes_of(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

template <class F>
std::size_t replay(const std::string& target, F&& body) {
  std::size_t count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kFuzz / target)) {
    if (!entry.is_regular_file()) continue;
    const std::string data = bytes_of(entry.path());
    EXPECT_NO_THROW(body(reinterpret_cast<const std::uint8_t*>(data.data()), data.size())) << entry.path();
    ++count;
  }
  return count;
}

TEST(Fuzz, TheSceneParsersRegressionInputsEndInAnInputErrorOrAScene) {
  EXPECT_GE(replay("scene", fuzz::scene_text), 10u);
}

TEST(Fuzz, TheSetParsersRegressionInputsEndInAnInputErrorOrAScene) {
  EXPECT_GE(replay("override", fuzz::override_text), 10u);
}

// The harness itself tells an InputError from anything else.
TEST(Fuzz, AnExceptionOtherThanAnInputErrorIsAFinding) {
  EXPECT_NO_THROW(fuzz::expect_input_error_only("t", [] { throw InputError("f", "k", "r"); }));
  EXPECT_THROW(fuzz::expect_input_error_only("t", [] { throw std::out_of_range("x"); }), fuzz::Finding);
}

}  // namespace
}  // namespace ringflow
