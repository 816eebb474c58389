// The mesh loader's fuzz regression inputs (tests/fuzz/mesh: what `make fuzz` found and hostile
// files written by hand; first byte even = STL, odd = OBJ) through the fuzzer's own body
// (tests/fuzz/harness_mesh.hpp): each ends in an InputError or a closed mesh, never anything else.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "fuzz/harness_mesh.hpp"

namespace {

TEST(Fuzz, TheMeshLoadersRegressionInputsEndInAnInputErrorOrAMesh) {
  const auto dir = std::filesystem::path(RINGFLOW_SOURCE_DIR) / "tests" / "fuzz" / "mesh";
  std::size_t count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(entry.path(), std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    const std::string data = bytes.str();
    EXPECT_NO_THROW(ringflow::fuzz::mesh_bytes(reinterpret_cast<const std::uint8_t*>(data.data()), data.size()))
        << entry.path();
    ++count;
  }
  EXPECT_GE(count, 10u);
}

}  // namespace
