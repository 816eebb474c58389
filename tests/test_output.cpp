// Output files: particles.h5 reopens with the documented shapes, ids are stable across frames,
// the XDMF lists the frames, nothing is left under a ".partial" name.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "io/hdf5_writer.hpp"
#include "sim/runner.hpp"
#include "test_util.hpp"

using namespace ringflow;

namespace {
struct RunFixture {
  std::filesystem::path dir, scene, out;
  int code = -1;
  RunFixture(const std::string& name, const std::vector<std::string>& overrides, double end_time = 0.1) {
    dir = test::temp_dir(name);
    scene = dir / "case.toml";
    out = dir / "out";
    test::write_file(scene, test::coarse_dam_break(0.02, end_time));
    RunOptions o;
    o.scene = scene;
    o.out_dir = out;
    o.overrides = overrides;
    o.quiet = true;
    code = run_case(o);
  }
  ~RunFixture() { std::filesystem::remove_all(dir); }
};
}  // namespace

TEST(Output, ParticleFileShapesAndStableIds) {
  RunFixture run("output", {"simulation.output_interval=0.05"});
  ASSERT_EQ(run.code, 0);
  const auto file = read_particle_file(run.out / "particles.h5");
  EXPECT_EQ(file.method, "mps");
  EXPECT_EQ(file.dimension, 2);
  EXPECT_DOUBLE_EQ(file.spacing, 0.02);
  EXPECT_NE(file.scene.find("[simulation]"), std::string::npos);
  EXPECT_FALSE(file.version.empty());
  ASSERT_EQ(file.frames.size(), 3u);  // t = 0, 0.05, 0.1
  EXPECT_DOUBLE_EQ(file.frames[0].time, 0.0);
  EXPECT_NEAR(file.frames[1].time, 0.05, 0.002);
  EXPECT_NEAR(file.frames[2].time, 0.1, 1e-12);
  const std::size_t n = file.frames[0].size();
  EXPECT_EQ(n, 200u + 48u * 4u + 2u * 4u * 50u);  // 10 x 20 fluid + floor (48 x 4) + sides (2 x 4 x 50)
  for (const auto& f : file.frames) {
    ASSERT_EQ(f.size(), n);
    EXPECT_EQ(f.position.size(), 3 * n);
    EXPECT_EQ(f.velocity.size(), 3 * n);
    EXPECT_EQ(f.pressure.size(), n);
    EXPECT_EQ(f.kind.size(), n);
    EXPECT_EQ(f.body.size(), n);
    // Rows are in id order and the ids are the same in every frame.
    EXPECT_EQ(f.id, file.frames[0].id);
    EXPECT_TRUE(std::is_sorted(f.id.begin(), f.id.end()));
    EXPECT_EQ(f.kind, file.frames[0].kind);
    for (std::size_t i = 0; i < n; ++i) EXPECT_DOUBLE_EQ(f.position[3 * i + 2], 0.0);  // z = 0 in 2D
    EXPECT_TRUE(std::all_of(f.body.begin(), f.body.end(), [](std::int32_t b) { return b == -1; }));
  }
  // Wall particles do not move; fluid particles do.
  const auto& a = file.frames.front();
  const auto& b = file.frames.back();
  double fluid_moved = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = std::hypot(b.position[3 * i] - a.position[3 * i], b.position[3 * i + 1] - a.position[3 * i + 1]);
    if (a.kind[i] == 0) fluid_moved = std::max(fluid_moved, d);
    else EXPECT_EQ(d, 0.0);
  }
  EXPECT_GT(fluid_moved, 0.01);

  const std::string xdmf = test::read_file(run.out / "particles.xdmf");
  EXPECT_NE(xdmf.find("CollectionType=\"Temporal\""), std::string::npos);
  EXPECT_NE(xdmf.find("particles.h5:/frames/000002/position"), std::string::npos);
  EXPECT_EQ(xdmf.find("/frames/000003"), std::string::npos);

  for (const auto& entry : std::filesystem::directory_iterator(run.out))
    EXPECT_NE(entry.path().extension(), ".partial") << "left over: " << entry.path();
}

TEST(Output, TimeseriesAndSummary) {
  RunFixture run("series", {"simulation.timeseries_interval=0.01", "simulation.output_interval=0"});
  ASSERT_EQ(run.code, 0);
  const std::string csv = test::read_file(run.out / "timeseries.csv");
  EXPECT_EQ(csv.rfind("step,time,dt,fluid_particles,max_speed,kinetic_energy,pressure_iterations,pressure_residual,"
                      "surge_front,surge_front_third\n",
                      0),
            0u);
  const auto rows = std::count(csv.begin(), csv.end(), '\n') - 1;
  EXPECT_GE(rows, 10);  // t = 0 and one row per 0.01 s
  EXPECT_LE(rows, 12);
  const auto file = read_particle_file(run.out / "particles.h5", false);
  EXPECT_EQ(file.frames.size(), 2u);  // output_interval = 0: first and last frame only
  const std::string summary = test::read_file(run.out / "summary.json");
  for (const char* key : {"\"case\": \"case\"", "\"method\": \"mps\"", "\"kernel\": \"hyperbolic\"", "\"dimension\": 2",
                          "\"fluid\": 200", "\"status\": \"ok\"", "\"lost_particles\": 0", "\"particle_steps_per_s\"",
                          "\"martin_moyce_rms\"", "\"martin_moyce_third_rms\"", "\"martin_moyce_third_rms_shift_0.175\"",
                          "\"timing\"", "\"solve_s\""})
    EXPECT_NE(summary.find(key), std::string::npos) << key << " missing in\n" << summary;
}

TEST(Output, InfoReadsFramesWithoutData) {
  RunFixture run("info", {});
  ASSERT_EQ(run.code, 0);
  const auto file = read_particle_file(run.out / "particles.h5", false);
  EXPECT_GE(file.frames.size(), 2u);
  EXPECT_TRUE(file.frames[0].position.empty());
  EXPECT_FALSE(file.frames[0].id.empty());
  EXPECT_THROW(read_particle_file(run.out / "summary.json"), std::runtime_error);
}
