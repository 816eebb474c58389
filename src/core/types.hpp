#pragma once
// Basic scalar and vector types shared by every module. SI units everywhere.
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace ringflow {

using Real = double;
using Vec3 = std::array<Real, 3>;  // z = 0 in 2D

// The usual operations on Vec3 (component-wise, left to right: the same sums as written out).
inline Vec3 operator+(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 operator-(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 operator-(const Vec3& a) { return {-a[0], -a[1], -a[2]}; }
inline Vec3 operator*(const Vec3& a, Real s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline Vec3 operator*(Real s, const Vec3& a) { return {s * a[0], s * a[1], s * a[2]}; }
inline Vec3& operator+=(Vec3& a, const Vec3& b) {
  a[0] += b[0];
  a[1] += b[1];
  a[2] += b[2];
  return a;
}
inline Real dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline Real norm2(const Vec3& a) { return dot(a, a); }
inline Real norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
// a / |a|, or 0 for the zero vector.
inline Vec3 unit(const Vec3& a) {
  const Real n = norm(a);
  return n > 0.0 ? a * (1.0 / n) : Vec3{0.0, 0.0, 0.0};
}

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
