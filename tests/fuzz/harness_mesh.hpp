#pragma once
// The mesh loader's fuzz target (tests/fuzz/harness.hpp): the bytes as an STL file (first byte
// even) or an OBJ file (odd), imported, analysed and checked for closure.
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "geometry/mesh.hpp"
#include "harness.hpp"

namespace ringflow::fuzz {

inline void mesh_bytes(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return;
  const char* ext = (data[0] & 1) ? ".obj" : ".stl";
  const auto file = std::filesystem::temp_directory_path() / ("ringflow_fuzz_" + std::to_string(getpid()) + ext);
  struct Remove {
    std::filesystem::path path;
    ~Remove() {
      std::error_code ec;
      std::filesystem::remove(path, ec);
    }
  } remove{file};
  {
    std::ofstream out(file, std::ios::binary);
    out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  }
  expect_input_error_only("mesh", [&] {
    const geometry::ImportResult r = geometry::import_mesh(file, geometry::Placement{});
    const geometry::MeshReport report = geometry::analyse(r.mesh);
    geometry::require_closed(report, file.string(), "mesh");
  });
}

}  // namespace ringflow::fuzz
