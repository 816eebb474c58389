#pragma once
// `ringflow run`: scene -> Simulation (sim/simulation.hpp) with the file observers, progress and
// signal handling -> summary.json.
#include <filesystem>
#include <string>
#include <vector>

#include "sim/modules.hpp"

namespace ringflow {

struct RunOptions {
  std::filesystem::path scene;
  std::filesystem::path out_dir;  // empty = out/<name>
  std::vector<std::string> overrides;
  int threads = 0;  // 0 = OpenMP default
  bool quiet = false;
  bool print_pipeline = false;  // print the particle counts and stages, then stop (nothing written)
  std::filesystem::path restart;  // a run's output folder: continue from its checkpoint.h5
  double checkpoint_interval = 600.0;  // wall-clock seconds between checkpoints; 0 = at the end only
  Modules modules;              // what the scene may need beyond the core (geometry, bodies)
};

// Exit codes: 0 ok, 2 bad input (InputError thrown before anything is written), 3 unstable,
// 130 interrupted. Throws InputError for bad input; other exceptions mean exit 1.
int run_case(const RunOptions& options);

}  // namespace ringflow
