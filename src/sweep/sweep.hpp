#pragma once
// `ringflow sweep`: one case run at every point of a grid (or of zipped lists) of scene keys, each
// point in its own folder, resumable, spread over local jobs and over MPI ranks (docs/sweep.md).
//
// The pieces: a SweepPlan (the points, their folders and overrides) built from the command line;
// a PointRecord per point (`sweep_point.toml`, written after the point's run ends) that a resumed
// sweep reads to skip finished points; sweep.csv rebuilt from the records and the points'
// summary.json; and run_sweep, which starts `ringflow run` child processes.
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace ringflow::sweep {

struct VariedKey {
  std::string key;                  // a scene key path, as --set takes it (pump.blades, fluid_region[0].max)
  std::vector<std::string> values;  // each a TOML value text, as --set takes it
  std::vector<std::string> labels;  // the same values for folder names and sweep.csv (strings unquoted)
};

// Parses `KEY=[V1, V2, ...]` (a TOML array; at least one value, no repeats). Throws InputError.
VariedKey parse_vary(const std::string& assignment);

struct SweepPoint {
  std::size_t index = 0;
  std::string folder;                                       // under the sweep's --out
  std::vector<std::pair<std::string, std::string>> values;  // key, TOML value text (one per varied key)
  std::vector<std::string> labels;                          // one per varied key
  std::vector<std::string> overrides() const;               // "KEY=VALUE" for `ringflow run --set`
};

struct SweepPlan {
  std::filesystem::path scene;
  std::vector<std::string> fixed;  // --set KEY=VALUE, applied to every point before the varied keys
  std::vector<VariedKey> varied;
  bool zip = false;
  std::vector<SweepPoint> points;
  // What a point runs with: the fixed --set list, then the point's values.
  std::vector<std::string> overrides_of(const SweepPoint& point) const;
};

// The full grid of the varied keys (the last key varying fastest), or with zip the lists paired
// element by element (all of one length). Throws InputError for an empty or inconsistent plan.
SweepPlan make_plan(const std::filesystem::path& scene, std::vector<std::string> fixed, std::vector<VariedKey> varied,
                    bool zip);

// What a finished (or failed) point leaves in its folder as sweep_point.toml.
struct PointRecord {
  std::string status;  // "ok" | "unstable" | "bad_input" | "interrupted" | "error"
  int exit_code = -1;
  std::string message;
  double wall_time_s = 0.0;
  std::string scene_digest;             // of the scene file's text, so an edited case reruns
  std::vector<std::string> overrides;   // the --set list the point ran with
};

std::string status_of_exit(int exit_code);
std::string scene_digest(const std::filesystem::path& scene);  // FNV-1a 64 of the file's bytes, hex
void write_record(const std::filesystem::path& folder, const PointRecord& record);  // atomically
// The record in folder, if there is a readable one.
bool read_record(const std::filesystem::path& folder, PointRecord& record);

// Whether a point needs a run: no record, a record of another scene or other overrides, an
// interrupted run, or (with retry_failed) a failed one.
bool needs_run(const SweepPoint& point, const SweepPlan& plan, const std::filesystem::path& out_dir,
               const std::string& digest, bool retry_failed);

// sweep.csv: one row per point of the plan, from its record and summary.json (empty cells where a
// measure does not apply or the point has not run). Written atomically; returns the rows written.
std::size_t write_sweep_csv(const SweepPlan& plan, const std::filesystem::path& out_dir);
// The column names of sweep.csv after the varied keys (docs/sweep.md).
const std::vector<std::string>& measure_columns();

struct SweepOptions {
  SweepPlan plan;
  std::filesystem::path out_dir;
  std::filesystem::path executable;  // the ringflow binary that runs the points
  int jobs = 1;                      // points at once (per rank)
  int cores = 0;                     // cores to divide among the jobs (0 = the machine's)
  bool retry_failed = false;
  bool quiet = false;
  bool plots = true;
  bool list_only = false;            // print the points and their state, run nothing
  // MPI: this rank's share is every size-th pending point from rank; barrier() separates the scan
  // of finished points from the runs; reduce_max combines the ranks' exit codes (identity locally).
  int rank = 0, size = 1, ranks_on_node = 1;
  std::function<void()> barrier = [] {};
  std::function<int(int)> reduce_max = [](int v) { return v; };
};

// Runs the sweep. Exit code: 0 all points ok; 4 some point failed (exit 2, 3 or 1); 130
// interrupted (SIGINT/SIGTERM: running points finish their step and write their last frame).
int run_sweep(const SweepOptions& options);

}  // namespace ringflow::sweep
