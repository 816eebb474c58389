#pragma once
// particles.h5 (one group per frame) and particles.xdmf (XDMF 3 temporal collection), both
// written under ".partial" names and renamed by finish(), so a crash never leaves a file that
// looks complete. Layout: docs/output.md.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/particles.hpp"

namespace ringflow {

struct FileAttributes {
  std::string method;
  int dimension = 2;
  Real spacing = 0.0;
  std::string scene;  // resolved scene as TOML
  std::string version;
};

class ParticleWriter {
 public:
  ParticleWriter() = default;
  ~ParticleWriter();
  ParticleWriter(const ParticleWriter&) = delete;
  ParticleWriter& operator=(const ParticleWriter&) = delete;

  // Creates DIR/<stem>.h5.partial.
  void open(const std::filesystem::path& dir, const std::string& stem, const FileAttributes& attrs);
  // Continues the particle file of an earlier run in `from_dir` (its final file, else its partial
  // one: the first that reads back and whose frame `frames - 1` is of step `last_step`): copied to
  // DIR/<stem>.h5.partial, the frames from `frames` on removed, the scene attribute replaced.
  // False when neither file holds those frames (nothing is opened then).
  bool resume(const std::filesystem::path& dir, const std::filesystem::path& from_dir, const std::string& stem,
              const FileAttributes& attrs, std::size_t frames, long last_step);
  // Writes the particles sorted by id, so row k of every frame is the same particle while none
  // is removed.
  void write_frame(const ParticleSet& ps, Real time, long step);
  // Closes the file, writes the XDMF and renames both to their final names.
  void finish();
  std::size_t frames() const { return frames_.size(); }
  bool is_open() const { return file_ >= 0; }

 private:
  struct FrameInfo {
    std::string group;
    Real time;
    std::size_t count;
  };
  void write_xdmf(const std::filesystem::path& path) const;

  std::int64_t file_ = -1;  // hid_t
  std::filesystem::path dir_;
  std::string stem_;
  std::vector<FrameInfo> frames_;
  std::vector<std::uint32_t> order_;
  std::vector<Real> buf3_, buf1_;
  std::vector<std::uint8_t> kind_buf_;
  std::vector<std::uint32_t> id_buf_;
  std::vector<std::int32_t> body_buf_;
};

// One frame read back (for `ringflow info`, tests and tools).
struct FrameData {
  std::string group;
  Real time = 0.0;
  long step = 0;
  std::vector<Real> position, velocity, pressure;  // N x 3, N x 3, N
  std::vector<std::uint8_t> kind;
  std::vector<std::uint32_t> id;
  std::vector<std::int32_t> body;
  std::size_t size() const { return id.size(); }
};

struct ParticleFile {
  std::string method, scene, version;
  int dimension = 0;
  Real spacing = 0.0;
  std::vector<FrameData> frames;
};

// Throws std::runtime_error with the file name on any failure. With `data = false` only the
// counts, times and steps are read.
ParticleFile read_particle_file(const std::filesystem::path& path, bool data = true);

}  // namespace ringflow
