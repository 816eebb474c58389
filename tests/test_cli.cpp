// The command line as a user meets it: exit codes, messages, and what is (not) written.
#include <gtest/gtest.h>

#include "test_util.hpp"

using namespace ringflow;

namespace {
const std::string kBinary = RINGFLOW_BINARY;

struct CliFixture {
  std::filesystem::path dir;
  explicit CliFixture(const std::string& name) : dir(test::temp_dir(name)) {}
  ~CliFixture() { std::filesystem::remove_all(dir); }
  test::CommandResult run(const std::string& args) { return test::run_command(kBinary + " " + args, dir / "log.txt"); }
};

std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }
}  // namespace

TEST(Cli, BadSceneExitsTwoWithFileKeyReasonAndWritesNothing) {
  CliFixture f("cli_bad");
  struct Case {
    std::string extra, override_arg, key, reason;
  };
  const std::vector<Case> cases = {
      {"\n[simulation]\n", "", "(syntax)", "malformed TOML"},  // duplicate table
      {"", "--set simulation.bogus=1", "simulation.bogus", "unknown key"},
      {"", "--set simulation.spacing='\"x\"'", "simulation.spacing", "expected a number"},
      {"", "--set simulation.spacing=0", "simulation.spacing", "must be positive"},
      {"", "--set simulation.end_time=-1", "simulation.end_time", "must be positive"},
      {"", "--set fluid.gravity='[0.0, -9.8, 0.0]'", "fluid.gravity", "expected 2 components"},
      {"", "--set fluid_region[0].max='[1.2, 0.4]'", "fluid_region[0].max", "overlaps the walls"},
      {"", "--set fluid_region[0].min='[2.0, 0.0]' --set fluid_region[0].max='[2.2, 0.4]'", "fluid_region[0].max",
       "lies outside"},
      {"", "--set fluid_region[0].max='[0.0, 0.4]'", "fluid_region[0].max", "must exceed min"},
      // A spacing in the wrong unit: refused at once with the estimate, before any allocation.
      {"", "--set simulation.spacing=1e-6", "simulation.spacing", "would hold up to 8.8e+11 particles"},
      {"", "--set simulation.spacing=2e-5", "simulation.spacing", "more than this machine's memory"},
      // A run that cannot finish: refused with its step count, not started.
      {"", "--set simulation.end_time=1e9", "simulation.end_time", "it cannot finish"},
  };
  for (const auto& c : cases) {
    const auto scene = f.dir / "case.toml";
    test::write_file(scene, test::coarse_dam_break(0.02, 0.1) + c.extra);
    const auto out = f.dir / "out";
    const auto r = f.run("run " + quoted(scene) + " --out " + quoted(out) + " " + c.override_arg);
    EXPECT_EQ(r.exit_code, 2) << c.key << ": " << r.output;
    EXPECT_NE(r.output.find(scene.string() + ": " + c.key + ": "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.reason), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << "output written for a bad scene (" << c.key << ")";
  }
  // A missing required key, a missing file, a missing reference file.
  test::write_file(f.dir / "nospacing.toml", "[simulation]\nmethod = \"mps\"\ndimension = 2\nend_time = 1.0\n");
  auto r = f.run("run " + quoted(f.dir / "nospacing.toml") + " --out " + quoted(f.dir / "out"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("simulation.spacing: required key is missing"), std::string::npos) << r.output;
  // Not a scene file at all: a directory, a device, something huge; refused without reading it.
  r = f.run("run " + quoted(f.dir));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find(": (file): is a directory, not a scene file"), std::string::npos) << r.output;
  r = f.run("run /dev/zero");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("/dev/zero: (file): is not a regular file"), std::string::npos) << r.output;
  {
    std::ofstream big(f.dir / "big.toml");
    big << std::string(17u << 20, '#');
  }
  r = f.run("run " + quoted(f.dir / "big.toml"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("big.toml: (file): is larger than 16 MiB"), std::string::npos) << r.output;
  std::filesystem::remove(f.dir / "big.toml");
  r = f.run("run " + quoted(f.dir / "absent.toml"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("absent.toml: (file): cannot open the scene file"), std::string::npos) << r.output;
  test::write_file(f.dir / "ref.toml", test::coarse_dam_break(0.02, 0.1, "", "[[probe]]\ntype = \"surge_front\"\nname = \"b\"\nreference = \"missing.csv\"\n"));
  r = f.run("run " + quoted(f.dir / "ref.toml") + " --out " + quoted(f.dir / "out"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("probe[1].reference: file not found"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(f.dir / "out"));
}

TEST(Cli, BadCommandLineExitsTwo) {
  CliFixture f("cli_args");
  EXPECT_EQ(f.run("").exit_code, 2);
  EXPECT_EQ(f.run("frobnicate").exit_code, 2);
  EXPECT_EQ(f.run("voxelise x.stl --spacing 0.01").exit_code, 2);
  const auto scene = f.dir / "case.toml";
  test::write_file(scene, test::coarse_dam_break(0.02, 0.1));
  auto r = f.run("run " + quoted(scene) + " --threads zero");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--threads"), std::string::npos);
  EXPECT_EQ(f.run("run " + quoted(scene) + " --frobnicate").exit_code, 2);
  EXPECT_EQ(f.run("--help").exit_code, 0);
  // Every command answers --help (and -h) with the usage, exit 0; info does not open a file "--help".
  for (const char* command : {"run --help", "run -h", "voxelise -h", "pump-geometry --help", "info --help",
                              "sweep --help", "keys --help"}) {
    r = f.run(command);
    EXPECT_EQ(r.exit_code, 0) << command << ": " << r.output;
    EXPECT_NE(r.output.find("usage:"), std::string::npos) << command;
  }
  // More threads than cores: a warning, and the run uses the cores there are.
  r = f.run("run " + quoted(scene) + " --out " + quoted(f.dir / "threads") + " --threads 1000 --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("--threads 1000 is more than the"), std::string::npos) << r.output;
  // --print-pipeline validates and lists the stages without running or writing anything.
  r = f.run("run " + quoted(scene) + " --out " + quoted(f.dir / "dry") + " --print-pipeline --set fluid.kinematic_viscosity=0");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // The printed list is the solver's stage list: no viscous stage when nu = 0, one with it.
  EXPECT_NE(r.output.find(". explicit: gravity"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(". viscosity:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("200 fluid"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(f.dir / "dry"));
  r = f.run("run " + quoted(scene) + " --print-pipeline --set fluid.kinematic_viscosity=1e-6");
  EXPECT_NE(r.output.find("1. viscosity: Laplacian of the velocity (Eq. 9"), std::string::npos) << r.output;
}

TEST(Cli, RunThenInfo) {
  CliFixture f("cli_run");
  const auto scene = f.dir / "case.toml";
  test::write_file(scene, test::coarse_dam_break(0.02, 0.1));
  const auto out = f.dir / "out";
  auto r = f.run("run " + quoted(scene) + " --out " + quoted(out) + " --threads 1 --set simulation.output_interval=0.05");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("status: ok"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("pipeline:"), std::string::npos);
  r = f.run("info " + quoted(out / "particles.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("3 frames"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("000002"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("200"), std::string::npos) << r.output;  // fluid count
  r = f.run("info " + quoted(out / "summary.json"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("summary.json: (file): "), std::string::npos) << r.output;
  // A truncated particle file (the first kB of a good one) and a folder: exit 2, named.
  {
    const std::string bytes = test::read_file(out / "particles.h5");
    std::ofstream(f.dir / "cut.h5", std::ios::binary) << bytes.substr(0, 1024);
  }
  r = f.run("info " + quoted(f.dir / "cut.h5"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("cut.h5: (file): "), std::string::npos) << r.output;
  r = f.run("info " + quoted(out));
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

TEST(Cli, InstabilityExitsThreeKeepingTheLastGoodFrame) {
  CliFixture f("cli_unstable");
  const auto scene = f.dir / "case.toml";
  test::write_file(scene, test::coarse_dam_break(0.02, 0.5));
  const auto out = f.dir / "out";
  // A speed limit below the collapse's own speed: the run must stop, not clamp.
  const auto r = f.run("run " + quoted(scene) + " --out " + quoted(out) + " --quiet --set simulation.speed_limit=0.5");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("exceeds the limit"), std::string::npos) << r.output;
  const std::string summary = test::read_file(out / "summary.json");
  EXPECT_NE(summary.find("\"status\": \"unstable\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("exceeds the limit 0.5 m/s"), std::string::npos) << summary;
  EXPECT_TRUE(std::filesystem::exists(out / "particles.h5"));
  EXPECT_TRUE(std::filesystem::exists(out / "particles.xdmf"));
  EXPECT_TRUE(std::filesystem::exists(out / "timeseries.csv"));
  EXPECT_FALSE(std::filesystem::exists(out / "particles.h5.partial"));
  // The final frame is the last good state: every fluid speed within the limit.
  const auto info = f.run("info " + quoted(out / "particles.h5"));
  EXPECT_EQ(info.exit_code, 0);
  // The run stopped before the front met the table: no comparison (null), not an RMS of 0, and the
  // block says it covers the simulated part only.
  EXPECT_NE(summary.find("\"martin_moyce_rms\": null"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"martin_moyce_points\": 0"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"partial\": \"the run ended (unstable) at t = "), std::string::npos) << summary;
  // A second run into the folder that fails the same way replaces the files; a run that cannot
  // start (bad input) leaves the earlier complete results where they were.
  const auto before = test::read_file(out / "summary.json");
  const auto bad = f.run("run " + quoted(scene) + " --out " + quoted(out) + " --quiet --set simulation.spacing=-1");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(test::read_file(out / "summary.json"), before);
  EXPECT_TRUE(std::filesystem::exists(out / "particles.h5"));
}

TEST(Cli, WallBreachExitsThreeWithTheInitialStateAsLastFrame) {
  // A time step far too long for the pressure to stop the fall (g dt^2 = 5 spacings): particles cross the floor in the
  // first step (speed limit raised so that the breach is what is detected).
  CliFixture f("cli_breach");
  const auto scene = f.dir / "case.toml";
  test::write_file(scene, test::coarse_dam_break(0.02, 0.5));
  const auto out = f.dir / "out";
  const auto r = f.run("run " + quoted(scene) + " --out " + quoted(out) +
                       " --quiet --set simulation.dt_max=0.1 --set simulation.cfl=1 --set simulation.speed_limit=1000");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("went through a wall"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(step 1, t = 0.1 s)"), std::string::npos) << r.output;
  const std::string summary = test::read_file(out / "summary.json");
  EXPECT_NE(summary.find("\"status\": \"unstable\""), std::string::npos);
  EXPECT_NE(summary.find("\"steps\": 0"), std::string::npos) << summary;  // the last good state is t = 0
  const auto info = f.run("info " + quoted(out / "particles.h5"));
  EXPECT_NE(info.output.find("1 frames"), std::string::npos) << info.output;
}

TEST(Cli, SigtermFinishesTheStepAndExits130) {
  CliFixture f("cli_term");
  const auto scene = f.dir / "case.toml";
  test::write_file(scene, test::coarse_dam_break(0.008, 50.0));  // far longer than the timeout
  const auto out = f.dir / "out";
  const auto r = test::run_command("timeout --preserve-status -s TERM 2 " + kBinary + " run " + quoted(scene) +
                                       " --out " + quoted(out) + " --quiet",
                                   f.dir / "log.txt");
  EXPECT_EQ(r.exit_code, 130) << r.output;
  const std::string summary = test::read_file(out / "summary.json");
  EXPECT_NE(summary.find("\"status\": \"interrupted\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("SIGTERM"), std::string::npos) << summary;
  EXPECT_TRUE(std::filesystem::exists(out / "particles.h5"));
  EXPECT_FALSE(std::filesystem::exists(out / "timeseries.csv.partial"));
}

TEST(Cli, SceneFormatDocShowsTheKeyTables) {
  // docs/scene-format.md holds the key tables that `ringflow keys` prints from the parser's own
  // table: a key added, renamed or re-documented in code without the doc fails here
  // (scripts/update_scene_doc.py rewrites them).
  CliFixture f("cli_keys");
  const std::string doc = test::read_file(std::filesystem::path(RINGFLOW_SOURCE_DIR) / "docs" / "scene-format.md");
  for (const std::string section : {"simulation", "fluid", "mps", "sph"}) {
    const auto r = f.run("keys " + section);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("| `"), std::string::npos) << r.output;
    const std::string block = "<!-- keys: " + section + " -->\n" + r.output + "<!-- end keys -->";
    EXPECT_NE(doc.find(block), std::string::npos) << "docs/scene-format.md: the [" << section
                                                  << "] table is not current; run scripts/update_scene_doc.py";
  }
  EXPECT_EQ(f.run("keys pump").exit_code, 2);
}
