// The ringflow command line (interfaces: Command line).
#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "core/types.hpp"
#include "io/hdf5_writer.hpp"
#include "sim/runner.hpp"

namespace {

const char* kUsage =
    "usage:\n"
    "  ringflow run CASE.toml [--out DIR] [--set KEY=VALUE]... [--threads N] [--quiet] [--print-pipeline]\n"
    "      --print-pipeline: validate the scene, print its particle counts and stages, run nothing\n"
    "  ringflow info FILE.h5\n"
    "  ringflow --version | --help\n"
    "planned (not available yet): voxelise, pump-geometry, sweep\n"
    "exit codes: 0 ok, 2 bad input, 3 numerical failure, 130 interrupted, 1 other errors\n";

int usage_error(const std::string& message) {
  std::fprintf(stderr, "ringflow: %s\n%s", message.c_str(), kUsage);
  return 2;
}

int command_run(const std::vector<std::string>& args) {
  ringflow::RunOptions options;
  for (std::size_t k = 0; k < args.size(); ++k) {
    const std::string& a = args[k];
    auto value = [&](const char* flag) -> std::string {
      if (k + 1 >= args.size()) throw ringflow::InputError("(command line)", flag, "expects a value");
      return args[++k];
    };
    if (a == "--out") options.out_dir = value("--out");
    else if (a == "--set") options.overrides.push_back(value("--set"));
    else if (a.rfind("--set=", 0) == 0) options.overrides.push_back(a.substr(6));
    else if (a == "--threads") {
      const std::string v = value("--threads");
      try {
        std::size_t used = 0;
        options.threads = std::stoi(v, &used);
        if (used != v.size() || options.threads < 1) throw std::invalid_argument(v);
      } catch (const std::exception&) {
        throw ringflow::InputError("(command line)", "--threads", "expects a positive integer, got '" + v + "'");
      }
    } else if (a == "--quiet") options.quiet = true;
    else if (a == "--print-pipeline") options.print_pipeline = true;
    else if (!a.empty() && a[0] == '-') throw ringflow::InputError("(command line)", a, "unknown option");
    else if (options.scene.empty()) options.scene = a;
    else throw ringflow::InputError("(command line)", a, "unexpected argument (one scene file only)");
  }
  if (options.scene.empty()) return usage_error("run: missing the scene file");
  return ringflow::run_case(options);
}

int command_info(const std::vector<std::string>& args) {
  if (args.size() != 1) return usage_error("info: expects one FILE.h5");
  ringflow::ParticleFile f;
  try {
    f = ringflow::read_particle_file(args[0], false);
  } catch (const std::exception& e) {
    throw ringflow::InputError(args[0], "(file)", e.what());
  }
  std::printf("%s: method %s, %dD, spacing %g m, version %s, %zu frames\n", args[0].c_str(), f.method.c_str(),
              f.dimension, f.spacing, f.version.c_str(), f.frames.size());
  std::printf("%-8s %12s %10s %10s %10s %10s %10s\n", "frame", "time [s]", "step", "particles", "fluid", "wall", "dummy");
  for (const auto& fr : f.frames) {
    std::size_t counts[3] = {0, 0, 0};
    for (auto k : fr.kind)
      if (k < 3) ++counts[k];
    std::printf("%-8s %12.6f %10ld %10zu %10zu %10zu %10zu\n", fr.group.c_str(), fr.time, fr.step, fr.size(), counts[0],
                counts[1], counts[2]);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) return usage_error("missing command");
  const std::string command = args[0];
  args.erase(args.begin());
  try {
    if (command == "--help" || command == "-h" || command == "help") {
      std::printf("%s", kUsage);
      return 0;
    }
    if (command == "--version") {
      std::printf("ringflow %s\n", RINGFLOW_VERSION);
      return 0;
    }
    if (command == "run") return command_run(args);
    if (command == "info") return command_info(args);
    if (command == "voxelise" || command == "pump-geometry" || command == "sweep")
      return usage_error("'" + command + "' is planned and not available yet");
    return usage_error("unknown command '" + command + "'");
  } catch (const ringflow::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ringflow: error: %s\n", e.what());
    return 1;
  }
}
