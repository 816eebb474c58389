// `ringflow sweep`: the plan of points, the records a resumed sweep reads, sweep.csv, and the
// command as a user meets it (failures recorded, resume, SIGINT, two MPI ranks).
#include <gtest/gtest.h>

#include <csignal>
#include <fstream>
#include <chrono>
#include <map>
#include <thread>

#include "core/types.hpp"
#include "io/json_reader.hpp"
#include "sweep/sweep.hpp"
#include "test_util.hpp"

using namespace ringflow;

namespace {

const std::string kBinary = RINGFLOW_BINARY;

std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

// sweep.csv as rows of column -> cell (no quoted commas in the cells these tests read).
std::vector<std::map<std::string, std::string>> read_csv(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
  auto split = [](const std::string& s) {
    std::vector<std::string> cells;
    std::string cell;
    bool quoted = false;
    for (char c : s) {
      if (c == '"') quoted = !quoted;
      else if (c == ',' && !quoted) {
        cells.push_back(cell);
        cell.clear();
      } else cell += c;
    }
    cells.push_back(cell);
    return cells;
  };
  while (std::getline(in, line)) {
    const auto cells = split(line);
    if (header.empty()) {
      header = cells;
      continue;
    }
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size() && k < cells.size(); ++k) row[header[k]] = cells[k];
    rows.push_back(row);
  }
  return rows;
}

std::filesystem::file_time_type mtime(const std::filesystem::path& p) { return std::filesystem::last_write_time(p); }

}  // namespace

TEST(Sweep, GridAndZipPlansGiveEveryPointItsValuesAndOneFolder) {
  const auto spacing = sweep::parse_vary("simulation.spacing=[0.02, 0.01]");
  const auto kernel = sweep::parse_vary("mps.kernel=[\"standard\", \"cubic\", \"hyperbolic\"]");
  ASSERT_EQ(spacing.values.size(), 2u);
  EXPECT_EQ(kernel.values[1], "'cubic'");  // as --set takes it: a TOML string
  EXPECT_EQ(kernel.labels[1], "cubic");    // as a folder and sweep.csv show it
  const auto grid = sweep::make_plan("case.toml", {"simulation.end_time=0.1"}, {spacing, kernel}, false);
  ASSERT_EQ(grid.points.size(), 6u);
  // The last key varies fastest; every combination once.
  EXPECT_EQ(grid.points[0].labels, (std::vector<std::string>{"0.02", "standard"}));
  EXPECT_EQ(grid.points[2].labels, (std::vector<std::string>{"0.02", "hyperbolic"}));
  EXPECT_EQ(grid.points[3].labels, (std::vector<std::string>{"0.01", "standard"}));
  EXPECT_EQ(grid.points[5].overrides(), (std::vector<std::string>{"simulation.spacing=0.01", "mps.kernel='hyperbolic'"}));
  EXPECT_EQ(grid.points[4].folder, "simulation.spacing=0.01_mps.kernel=cubic");
  // Zipped lists pair element by element.
  const auto rpm = sweep::parse_vary("pump.rpm=[600, 1200, 2400]");
  const auto zipped = sweep::make_plan("case.toml", {}, {kernel, rpm}, true);
  ASSERT_EQ(zipped.points.size(), 3u);
  EXPECT_EQ(zipped.points[2].labels, (std::vector<std::string>{"hyperbolic", "2400"}));
  // An array value names a folder without brackets or spaces.
  const auto region = sweep::parse_vary("fluid_region[0].max=[[0.2, 0.4], [0.3, 0.4]]");
  EXPECT_EQ(region.values[0], "[0.2, 0.4]");
  // Numbers as written, floats kept floats: folder names read as the command line did.
  const auto times = sweep::parse_vary("simulation.end_time=[0.008, 1.0, 2.5e-5, 3]");
  EXPECT_EQ(times.values, (std::vector<std::string>{"0.008", "1.0", "2.5e-05", "3"}));
  const auto r = sweep::make_plan("case.toml", {}, {region}, false);
  EXPECT_EQ(r.points[1].folder.find_first_of(" []"), std::string::npos) << r.points[1].folder;
  EXPECT_NE(r.points[0].folder, r.points[1].folder);
}

TEST(Sweep, MalformedVaryListsAndInconsistentPlansAreRefusedByName) {
  auto refused = [](auto&& f, const std::string& key, const std::string& reason) {
    try {
      f();
      ADD_FAILURE() << "accepted: " << key;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << e.what();
    }
  };
  refused([] { sweep::parse_vary("simulation.spacing"); }, "--vary", "expects KEY=[V1, V2, ...]");
  refused([] { sweep::parse_vary("simulation.spacing=0.02"); }, "--vary simulation.spacing", "TOML array");
  refused([] { sweep::parse_vary("simulation.spacing=[0.02,"); }, "--vary simulation.spacing", "TOML array");
  refused([] { sweep::parse_vary("simulation.spacing=[]"); }, "--vary simulation.spacing", "empty");
  refused([] { sweep::parse_vary("pump.blades=[6, 8, 6]"); }, "--vary pump.blades", "listed twice");
  const auto a = sweep::parse_vary("pump.blades=[6, 8]");
  const auto b = sweep::parse_vary("pump.rpm=[600, 1200, 2400]");
  refused([&] { sweep::make_plan("c.toml", {}, {}, false); }, "--vary", "at least one");
  refused([&] { sweep::make_plan("c.toml", {}, {a, b}, true); }, "--zip", "one length");
  refused([&] { sweep::make_plan("c.toml", {}, {a, a}, false); }, "--vary pump.blades", "varied twice");
  refused([&] { sweep::make_plan("c.toml", {"pump.blades=10"}, {a}, false); }, "--set pump.blades", "also varied");
}

TEST(Sweep, JsonReaderReadsSummariesAndNamesWhereTheyAreBroken) {
  const auto t = parse_json_object(
      R"({"case": "a \"b\"\n", "steps": 12, "ok": true, "none": null, "particles": {"fluid": 3, "wall": 4},)"
      R"( "validation": {"water_ring:ring": {"torque": -7.5e-1, "by_angle": [1, 2.5, -3]}}, "empty": [], "o": {}})");
  EXPECT_EQ(t["case"].value_or(std::string()), "a \"b\"\n");
  EXPECT_DOUBLE_EQ(t["steps"].value_or(0.0), 12.0);
  EXPECT_TRUE(t["ok"].value_or(false));
  EXPECT_FALSE(t.contains("none"));
  EXPECT_DOUBLE_EQ(t.at_path("particles.wall").value_or(0.0), 4.0);
  EXPECT_DOUBLE_EQ(t.at_path("validation.water_ring:ring.torque").value_or(0.0), -0.75);
  EXPECT_DOUBLE_EQ(t.at_path("validation.water_ring:ring.by_angle[2]").value_or(0.0), -3.0);
  for (const char* bad : {"{\"a\": 1,}", "{\"a\" 1}", "{\"a\": [1, 2}", "{\"a\": \"x}", "[1]", "{\"a\": 1} x"}) {
    try {
      (void)parse_json_object(bad);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("malformed JSON at offset"), std::string::npos) << e.what();
    }
  }
}

TEST(Sweep, EveryPointRunsInItsFolderFailuresAreRecordedAndAResumeRunsOnlyWhatIsMissing) {
  const auto dir = test::temp_dir("sweep_cli");
  const auto scene = dir / "dam.toml";
  test::write_file(scene, test::coarse_dam_break(0.02, 0.1));
  const auto out = dir / "sweep";
  // Six points: two spacings, each stable and with a speed limit it must break (exit 3), and a
  // third spacing no scene accepts (exit 2 for both of its points, recorded without a run).
  const std::string command = kBinary + " sweep " + quoted(scene) +
                              " --vary 'simulation.spacing=[0.02, 0.016, -1]' --vary 'simulation.speed_limit=[0.0, 0.01]'"
                              " --set simulation.end_time=0.15 --jobs 2 --out " + quoted(out);
  auto r = test::run_command(command, dir / "log1.txt");
  EXPECT_EQ(r.exit_code, 4) << r.output;  // some point failed
  auto rows = read_csv(out / "sweep.csv");
  ASSERT_EQ(rows.size(), 6u) << r.output;
  std::map<std::string, int> statuses;
  for (const auto& row : rows) {
    ++statuses[row.at("status")];
    const auto folder = out / row.at("folder");
    if (row.at("simulation.spacing") == "-1") {
      EXPECT_EQ(row.at("status"), "bad_input");
      EXPECT_EQ(row.at("exit_code"), "2");
      EXPECT_NE(row.at("message").find("simulation.spacing: must be positive"), std::string::npos) << row.at("message");
      continue;
    }
    // The resolved scene of the point holds its values.
    const std::string resolved = test::read_file(folder / "scene.toml");
    EXPECT_NE(resolved.find("spacing = " + row.at("simulation.spacing")), std::string::npos) << resolved;
    const auto summary = parse_json_object(test::read_file(folder / "summary.json"));
    if (row.at("simulation.speed_limit") == "0.01") {
      EXPECT_EQ(row.at("status"), "unstable");
      EXPECT_EQ(row.at("exit_code"), "3");
      EXPECT_EQ(summary["status"].value_or(std::string()), "unstable");
      EXPECT_NE(row.at("message").find("unstable"), std::string::npos) << row.at("message");
    } else {
      EXPECT_EQ(row.at("status"), "ok");
      // The csv carries the point's own summary: steps, particles and the front error.
      EXPECT_EQ(std::stod(row.at("steps")), summary["steps"].value_or(-1.0));
      EXPECT_EQ(std::stod(row.at("fluid_particles")), summary.at_path("particles.fluid").value_or(-1.0));
      EXPECT_NEAR(std::stod(row.at("front_rms")), summary.at_path("validation.martin_moyce_rms").value_or(-1.0), 1e-6);
      EXPECT_GT(std::stod(row.at("wall_time_s")), 0.0);
    }
  }
  EXPECT_EQ(statuses["ok"], 2);
  EXPECT_EQ(statuses["unstable"], 2);
  EXPECT_EQ(statuses["bad_input"], 2);
  // Coarser spacing, fewer particles: the points really ran with their own values.
  EXPECT_LT(std::stod(rows[0].at("fluid_particles")), std::stod(rows[2].at("fluid_particles")));
  EXPECT_TRUE(std::filesystem::exists(out / "plot_simulation.spacing.png")) << test::read_file(out / "plots.log");

  // Resume: a point whose record is gone reruns; finished ones and recorded failures do not.
  const auto kept = out / rows[0].at("folder") / "summary.json";
  const auto kept_time = mtime(kept);
  std::filesystem::remove(out / rows[2].at("folder") / "sweep_point.toml");
  r = test::run_command(command, dir / "log2.txt");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("5 finished before, 1 to run"), std::string::npos) << r.output;
  EXPECT_EQ(mtime(kept), kept_time);
  EXPECT_EQ(read_csv(out / "sweep.csv").size(), 6u);
  // --list tells each point's state and what a run would do, and runs nothing.
  r = test::run_command(command + " --list", dir / "list.txt");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("ok           skip   " + rows[0].at("folder")), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("unstable     skip   " + rows[1].at("folder")), std::string::npos) << r.output;
  EXPECT_EQ(mtime(kept), kept_time);
  // --retry-failed reruns the four failures (and they fail again).
  r = test::run_command(command + " --retry-failed", dir / "log3.txt");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("2 finished before, 4 to run"), std::string::npos) << r.output;
  // A different --set is another sweep for every point: nothing is skipped.
  r = test::run_command(kBinary + " sweep " + quoted(scene) + " --vary 'simulation.spacing=[0.02]' --set "
                        "simulation.end_time=0.1 --out " + quoted(out) + " --no-plots", dir / "log4.txt");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("0 finished before, 1 to run"), std::string::npos) << r.output;
  // A key no scene accepts is the sweep's own bad input: exit 2, nothing written.
  r = test::run_command(kBinary + " sweep " + quoted(scene) + " --vary 'simulation.bogus=[1, 2]' --out " +
                        quoted(dir / "none"), dir / "log5.txt");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("simulation.bogus: unknown key"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "none"));
  std::filesystem::remove_all(dir);
}

TEST(Sweep, AnInterruptedSweepKeepsItsFinishedPointsAndAResumeRerunsOnlyTheStoppedOne) {
  const auto dir = test::temp_dir("sweep_int");
  const auto scene = dir / "dam.toml";
  test::write_file(scene, test::coarse_dam_break(0.01, 1.0));
  const auto out = dir / "sweep";
  // The first point is short, the second long enough to be stopped by SIGINT while it runs.
  const std::string command = kBinary + " sweep " + quoted(scene) +
                              " --vary 'simulation.end_time=[0.05, 30.0]' --jobs 1 --no-plots --out " + quoted(out);
  // Started in the background, stopped by SIGINT once the short point has finished; while it runs, a
  // second sweep into the folder is refused.
  const std::string pid_file = (dir / "pid").string(), rc_file = (dir / "rc1").string();
  ASSERT_EQ(std::system(("(" + command + " > " + quoted(dir / "log1.txt") + " 2>&1 & echo $! > " + pid_file +
                         "; wait $!; echo $? > " + rc_file + ") &").c_str()), 0);
  const auto first_record = out / "simulation.end_time=0.05" / "sweep_point.toml";
  for (int k = 0; k < 1200 && !std::filesystem::exists(first_record); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(std::filesystem::exists(first_record)) << test::read_file(dir / "log1.txt");
  auto r = test::run_command(command, dir / "log_second.txt");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--out: another sweep is running in"), std::string::npos) << r.output;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the long point under way
  ASSERT_EQ(std::system(("kill -INT $(cat " + pid_file + ")").c_str()), 0);
  for (int k = 0; k < 600 && !std::filesystem::exists(rc_file); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  r.output = test::read_file(dir / "log1.txt");
  EXPECT_EQ(test::read_file(rc_file), "130\n") << r.output;
  auto rows = read_csv(out / "sweep.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].at("status"), "ok");
  EXPECT_EQ(rows[1].at("status"), "interrupted") << r.output;
  EXPECT_NE(rows[1].at("message").find("interrupted: stopped by SIGINT"), std::string::npos) << rows[1].at("message");
  // The stopped point wrote its last frame and an interrupted summary, as `ringflow run` does.
  const auto summary = parse_json_object(test::read_file(out / rows[1].at("folder") / "summary.json"));
  EXPECT_EQ(summary["status"].value_or(std::string()), "interrupted");
  EXPECT_TRUE(std::filesystem::exists(out / rows[1].at("folder") / "particles.h5"));
  // The resume skips the finished point and reruns the interrupted one (stopped again here).
  const auto kept = out / rows[0].at("folder") / "summary.json";
  const auto kept_time = mtime(kept);
  r = test::run_command("timeout --preserve-status -s INT 5 " + command, dir / "log2.txt");
  EXPECT_EQ(r.exit_code, 130) << r.output;
  EXPECT_NE(r.output.find("1 finished before, 1 to run"), std::string::npos) << r.output;
  EXPECT_EQ(mtime(kept), kept_time);
  std::filesystem::remove_all(dir);
}

TEST(Sweep, TwoMpiRanksShareThePointsAndRankZeroWritesTheTable) {
#ifndef RINGFLOW_TEST_MPI
  GTEST_SKIP() << "ringflow is built without MPI (libopenmpi-dev not found)";
#else
  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) GTEST_SKIP() << "mpirun is not installed";
  const auto dir = test::temp_dir("sweep_mpi");
  const auto scene = dir / "dam.toml";
  test::write_file(scene, test::coarse_dam_break(0.02, 0.1));
  const auto out = dir / "sweep";
  // CI runs as root: Debian's Open MPI refuses that unless told; --oversubscribe lets two ranks
  // start where the launcher counts fewer free slots.
  std::string mpirun = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 "
                       "mpirun -n 2 --bind-to none ";
#ifdef RINGFLOW_SANITIZED
  // make test-sanitize: Open MPI's plugins keep allocations until exit and are unloaded before
  // LeakSanitizer reports them (no module to suppress by): the ranks run without leak checks.
  mpirun = "ASAN_OPTIONS=detect_leaks=0 " + mpirun;
#endif
  auto r = test::run_command(mpirun + kBinary + " sweep " + quoted(scene) +
                             " --vary 'simulation.spacing=[0.02, 0.018, 0.016, 0.014]' --no-plots --out " + quoted(out),
                             dir / "log.txt");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("2 ranks"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("sweep[rank 1]"), std::string::npos) << r.output;
  const auto rows = read_csv(out / "sweep.csv");
  ASSERT_EQ(rows.size(), 4u);
  for (const auto& row : rows) EXPECT_EQ(row.at("status"), "ok") << row.at("folder");
  // Each point ran once: rank 1 took the 2nd and 4th.
  std::size_t by_rank1 = 0;
  for (const auto& row : rows)
    if (r.output.find("sweep[rank 1]: " + row.at("folder") + ": ok") != std::string::npos) ++by_rank1;
  EXPECT_EQ(by_rank1, 2u) << r.output;
  // A resume under MPI skips them all.
  r = test::run_command(mpirun + kBinary + " sweep " + quoted(scene) +
                            " --vary 'simulation.spacing=[0.02, 0.018, 0.016, 0.014]' --no-plots --out " + quoted(out),
                        dir / "log2.txt");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("4 finished before, 0 to run"), std::string::npos) << r.output;
  std::filesystem::remove_all(dir);
#endif
}
