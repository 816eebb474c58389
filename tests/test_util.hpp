#pragma once
// Helpers shared by the tests: temporary folders, scene text, running the CLI.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

namespace ringflow::test {

inline std::filesystem::path temp_dir(const std::string& name) {
  static std::mt19937_64 rng(std::random_device{}());
  auto dir = std::filesystem::temp_directory_path() / ("ringflow_test_" + name + "_" + std::to_string(rng() % 1000000000));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// s with the first occurrence of a replaced by b (the text must contain a).
inline std::string replace_once(std::string s, const std::string& a, const std::string& b) {
  const auto pos = s.find(a);
  if (pos == std::string::npos) throw std::logic_error("test text lacks " + a);
  return s.replace(pos, a.size(), b);
}

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// Runs a shell command line, capturing its output.
inline CommandResult run_command(const std::string& command, const std::filesystem::path& log) {
  const int status = std::system((command + " > '" + log.string() + "' 2>&1").c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.output = read_file(log);
  return r;
}

// A small 2D dam break at a coarse spacing (fast), with optional extra TOML.
inline std::string coarse_dam_break(double spacing, double end_time, const std::string& extra_mps = "",
                                    const std::string& extra = "") {
  std::ostringstream os;
  os << "[simulation]\nmethod = \"mps\"\ndimension = 2\nspacing = " << spacing << "\nend_time = " << end_time
     << "\noutput_interval = 0.05\n"
     << "[fluid]\n"
     << "[mps]\n"
     << extra_mps << "\n[[fluid_region]]\nmin = [0.0, 0.0]\nmax = [0.2, 0.4]\n"
     << "[[wall]]\nshape = \"tank\"\nmin = [0.0, 0.0]\nmax = [0.8, 1.0]\n"
     << "[[probe]]\ntype = \"surge_front\"\nreference = \"" << RINGFLOW_SOURCE_DIR
     << "/cases/data/martin_moyce_1952_surge_front_2d_n2-2_a2.25in_table.csv\"\n"
     << extra;
  return os.str();
}

}  // namespace ringflow::test
