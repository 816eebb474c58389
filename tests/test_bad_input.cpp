// Bad input as a hostile user gives it, through the executable: every case exits 2 with a message
// `FILE: KEY: reason` and writes nothing (no output folder; an existing file is left as it was).
// With Cli.BadSceneExitsTwoWithFileKeyReasonAndWritesNothing, Cli.BadCommandLineExitsTwo and the
// geometry CLI tests, the suite holds more than 60 distinct bad inputs.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "test_util.hpp"

using namespace ringflow;

namespace {

const std::string kBinary = RINGFLOW_BINARY;
const std::filesystem::path kSource = RINGFLOW_SOURCE_DIR;

struct BadInput {
  std::string name;
  std::string args;      // after `ringflow`; {scene}, {out}, {dir}, {meshes}, {cases} are filled in
  std::string scene_extra;  // appended to the coarse dam break written as {scene}
  std::string message;   // expected in the output: "FILE: KEY: " with the same fields filled in
  std::string reason;    // a word of the reason
};

std::string fill(std::string s, const std::map<std::string, std::string>& fields) {
  for (const auto& [key, value] : fields)
    for (std::size_t pos; (pos = s.find(key)) != std::string::npos;) s.replace(pos, key.size(), value);
  return s;
}

std::string mesh_wall(const std::string& file) {
  return "[[wall]]\nshape = \"mesh\"\nmesh = \"" + file + "\"\nunits = \"m\"\n";
}

TEST(BadInput, EachOfFortySixBadInputsExitsTwoWithFileKeyReasonAndWritesNothing) {
  const auto dir = test::temp_dir("bad_input");
  const std::string body_at = "[[body]]\nname = \"rotor\"\nshape = \"box\"\nmin = [0.5, 0.5]\nmax = [0.6, 0.6]\n";
  const std::vector<BadInput> cases = {
      // Scene keys: types and impossible values.
      {"method", "run {scene} --out {out} --set simulation.method=fem", "", "{scene}: simulation.method: ", "fem"},
      {"dimension", "run {scene} --out {out} --set simulation.dimension=4", "", "{scene}: simulation.dimension: ", "2"},
      {"cfl zero", "run {scene} --out {out} --set simulation.cfl=0", "", "{scene}: simulation.cfl: ", "(0, 1]"},
      {"dt_max zero", "run {scene} --out {out} --set simulation.dt_max=0", "", "{scene}: simulation.dt_max: ", "positive"},
      {"output interval", "run {scene} --out {out} --set simulation.output_interval=-1", "",
       "{scene}: simulation.output_interval: ", ">= 0"},
      {"spacing nan", "run {scene} --out {out} --set simulation.spacing=nan", "", "{scene}: simulation.spacing: ", "not finite"},
      {"spacing inf", "run {scene} --out {out} --set simulation.spacing=inf", "", "{scene}: simulation.spacing: ", "finite"},
      {"density", "run {scene} --out {out} --set fluid.density=0", "", "{scene}: fluid.density: ", "positive"},
      {"viscosity", "run {scene} --out {out} --set fluid.kinematic_viscosity=-1", "", "{scene}: fluid.kinematic_viscosity: ",
       ">= 0"},
      {"mps kernel", "run {scene} --out {out} --set mps.kernel=gauss", "", "{scene}: mps.kernel: ", "gauss"},
      {"mps tolerance", "run {scene} --out {out} --set mps.solver_tolerance=0", "", "{scene}: mps.solver_tolerance: ", "(0, 1)"},
      {"preconditioner", "run {scene} --out {out} --set mps.preconditioner=ilu", "", "{scene}: mps.preconditioner: ", "ilu"},
      {"sph kernel", "run {scene} --out {out} --set simulation.method=sph --set sph.kernel=nope", "", "{scene}: sph.kernel: ",
       "nope"},
      {"unknown table", "run {scene} --out {out}", "[solver]\nx = 1\n", "{scene}: solver: ", "unknown"},
      {"wall shape", "run {scene} --out {out}", "[[wall]]\nshape = \"sphere\"\n", "{scene}: wall[1].shape: ", "sphere"},
      {"probe type", "run {scene} --out {out}", "[[probe]]\ntype = \"vorticity\"\n", "{scene}: probe[1].type: ", "vorticity"},
      {"probe position", "run {scene} --out {out}", "[[probe]]\ntype = \"pressure\"\nname = \"p\"\n",
       "{scene}: probe[1].position: ", "required"},
      {"probe name twice", "run {scene} --out {out}",
       "[[probe]]\ntype = \"pressure\"\nname = \"p\"\nposition = [0.1, 0.02]\n[[probe]]\ntype = \"pressure\"\nname = \"p\"\nposition = [0.1, 0.03]\n",
       "{scene}: probe[2].name: ", "p"},
      {"motion type", "run {scene} --out {out}", body_at + "[body.motion]\ntype = \"wobble\"\ncenter = [0.55, 0.55]\n", "{scene}: body[0].motion.type: ",
       "wobble"},
      {"motion rpm nan", "run {scene} --out {out}", body_at + "[body.motion]\ntype = \"rotation\"\ncenter = [0.55, 0.55]\nrpm = nan\n",
       "{scene}: body[0].motion.rpm: ", "finite"},
      // Meshes: missing, garbage, open, empty, a directory.
      {"mesh missing", "run {scene} --out {out}", mesh_wall("{dir}/absent.stl"), "{scene}: wall[1].mesh: ", "not found: {dir}/absent.stl"},
      {"mesh garbage", "run {scene} --out {out}", mesh_wall("{meshes}/garbage.stl"), "garbage.stl: wall[1]", "STL"},
      {"mesh open", "run {scene} --out {out}", mesh_wall("{meshes}/open_box.stl"), "open_box.stl: wall[1]", "open"},
      {"mesh empty", "run {scene} --out {out}", mesh_wall("{meshes}/empty.stl"), "empty.stl: wall[1]", "empty"},
      {"mesh directory", "run {scene} --out {out}", mesh_wall("{dir}"), "{scene}: wall[1].mesh: ", "is a directory"},
      {"mesh device", "run {scene} --out {out}", mesh_wall("/dev/zero"), "{scene}: wall[1].mesh: ", "not a regular file"},
      // The pump's design keys.
      {"pump blades", "run {cases}/liquid_ring_pump_2d.toml --out {out} --set pump.blades=0", "",
       "{cases}/liquid_ring_pump_2d.toml: pump.blades: ", "at least 1"},
      {"pump eccentricity", "run {cases}/liquid_ring_pump_2d.toml --out {out} --set pump.eccentricity=0.5", "",
       "{cases}/liquid_ring_pump_2d.toml: pump.casing_radius: ", "must fit inside the casing"},
      {"pump rpm", "run {cases}/liquid_ring_pump_2d.toml --out {out} --set pump.rpm=-5.0", "",
       "{cases}/liquid_ring_pump_2d.toml: pump.rpm: ", "positive"},
      // --set paths and values.
      {"set without value", "run {scene} --out {out} --set simulation.spacing", "", "{scene}: simulation.spacing: ", "KEY=VALUE"},
      {"set index past the end", "run {scene} --out {out} --set fluid_region[7].max=[1.0,1.0]", "",
       "{scene}: fluid_region[7].max: ", "range"},
      {"set index overflow", "run {scene} --out {out} --set fluid_region[99999999999999999999].max=[1.0,1.0]", "",
       "{scene}: fluid_region[99999999999999999999].max: ", "range"},
      {"set empty segment", "run {scene} --out {out} --set simulation..spacing=1", "", "{scene}: simulation..spacing: ", "empty"},
      {"set through a value", "run {scene} --out {out} --set simulation.spacing.x=1", "", "{scene}: simulation.spacing.x: ",
       "not a table"},
      {"set array type", "run {scene} --out {out} --set simulation.spacing=[1,2]", "", "{scene}: simulation.spacing: ", "number"},
      // The command line.
      {"threads zero", "run {scene} --out {out} --threads 0", "", "(command line): --threads: ", "positive"},
      {"threads negative", "run {scene} --out {out} --threads -2", "", "(command line): --threads: ", "positive"},
      {"threads fraction", "run {scene} --out {out} --threads 1.5", "", "(command line): --threads: ", "positive"},
      {"checkpoint interval negative", "run {scene} --out {out} --checkpoint-interval -1", "",
       "(command line): --checkpoint-interval: ", ">= 0"},
      {"checkpoint interval word", "run {scene} --out {out} --checkpoint-interval often", "",
       "(command line): --checkpoint-interval: ", "often"},
      {"restart without checkpoint", "run {scene} --out {out} --restart {dir}", "", "{dir}/checkpoint.h5: --restart: ", "no checkpoint"},
      {"restart from a text file", "run {scene} --out {out} --restart {dir}/textckpt", "", "{dir}/textckpt/checkpoint.h5: --restart: ",
       "not an HDF5"},
      {"two scene files", "run {scene} {scene} --out {out}", "", "(command line): {scene}: ", "one scene"},
      {"output under a file", "run {scene} --out {dir}/afile/out", "", "{dir}/afile/out: --out: ", "not a folder"},
      {"info on text", "info {dir}/afile", "", "{dir}/afile: (file): ", "HDF5"},
      {"info on a cut file", "info {dir}/cut.h5", "", "{dir}/cut.h5: (file): ", "HDF5"},
  };
  test::write_file(dir / "afile", "a regular file\n");
  std::filesystem::create_directories(dir / "textckpt");
  test::write_file(dir / "textckpt" / "checkpoint.h5", "not a checkpoint\n");
  {  // an HDF5 particle file cut in half
    const auto scene = dir / "whole.toml";
    test::write_file(scene, test::coarse_dam_break(0.02, 0.05));
    ASSERT_EQ(test::run_command(kBinary + " run '" + scene.string() + "' --out '" + (dir / "whole").string() + "' --quiet",
                                dir / "whole.log").exit_code, 0);
    const std::string bytes = test::read_file(dir / "whole" / "particles.h5");
    test::write_file(dir / "cut.h5", bytes.substr(0, bytes.size() / 2));
  }
  std::set<std::string> names;
  for (const BadInput& c : cases) {
    ASSERT_TRUE(names.insert(c.name).second) << "two cases named " << c.name;
    const auto scene = dir / "case.toml";
    const auto out = dir / "out";
    const std::map<std::string, std::string> fields = {{"{scene}", scene.string()}, {"{out}", out.string()},
                                                       {"{dir}", dir.string()},
                                                       {"{meshes}", (kSource / "meshes" / "test").string()},
                                                       {"{cases}", (kSource / "cases").string()}};
    std::filesystem::remove_all(out);  // one failing case does not fail the next
    test::write_file(scene, test::coarse_dam_break(0.02, 0.1) + fill(c.scene_extra, fields));
    const auto r = test::run_command(kBinary + " " + fill(c.args, fields), dir / "log.txt");
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(fill(c.message, fields)), std::string::npos) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(fill(c.reason, fields)), std::string::npos) << c.name << ": " << r.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << c.name << ": output written";
  }
  EXPECT_GE(cases.size(), 46u);
  EXPECT_EQ(test::read_file(dir / "afile"), "a regular file\n");
  std::filesystem::remove_all(dir);
}

}  // namespace
