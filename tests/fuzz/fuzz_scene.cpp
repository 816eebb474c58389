// libFuzzer target (make fuzz): see tests/fuzz/harness.hpp.
#include <cstdio>
#include <cstdlib>

#include "harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    ringflow::fuzz::scene_text(data, size);
  } catch (const ringflow::fuzz::Finding& e) {
    std::fprintf(stderr, "finding: %s\n", e.what());
    std::abort();
  }
  return 0;
}
