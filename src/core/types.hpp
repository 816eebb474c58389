#pragma once
// Basic scalar and vector types shared by every module. SI units everywhere.
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace ringflow {

using Real = double;
using Vec3 = std::array<Real, 3>;  // z = 0 in 2D

enum class ParticleKind : std::uint8_t { Fluid = 0, Wall = 1, Dummy = 2 };

// An error in user input (scene, option, mesh): the CLI prints "FILE: KEY: reason", exits 2.
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::string key, std::string reason)
      : std::runtime_error(file + ": " + key + ": " + reason),
        file_(std::move(file)), key_(std::move(key)), reason_(std::move(reason)) {}
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string file_, key_, reason_;
};

// A numerical failure inside a step (non-finite positions, a runaway particle, a broken pressure
// matrix): the runner stops with exit code 3 and keeps the last good state.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace ringflow
