// libFuzzer target (make fuzz): see tests/fuzz/harness_mesh.hpp.
#include <cstdio>
#include <cstdlib>

#include "harness_mesh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    ringflow::fuzz::mesh_bytes(data, size);
  } catch (const ringflow::fuzz::Finding& e) {
    std::fprintf(stderr, "finding: %s\n", e.what());
    std::abort();
  }
  return 0;
}
