#pragma once
// A time step as data (PySPH's schemes, SPlisHSPlasH's TimeStep): an ordered list of named stages,
// each a function of dt with its own timer. A solver builds its list once from its settings and
// step() runs it; --print-pipeline, the timing block of summary.json and the tests read the same
// list, so what is printed is what runs. A stage that a scene does not need is not in the list.
#include <chrono>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/types.hpp"

namespace ringflow {

struct Stage {
  std::string name;                  // an identifier: the timing key is "<name>_s"
  std::string description;           // one line: what it computes, with its equation and settings
  std::vector<std::string> details;  // further lines (per body, per module)
  std::function<void(Real dt)> run;
  double seconds = 0.0;              // time spent in it so far
  long calls = 0;
};

class Pipeline {
 public:
  Stage& add(std::string name, std::string description, std::function<void(Real)> run) {
    stages_.push_back(Stage{std::move(name), std::move(description), {}, std::move(run)});
    return stages_.back();
  }
  // Runs every stage in order, each timed.
  void run(Real dt) {
    for (Stage& s : stages_) {
      const auto t0 = std::chrono::steady_clock::now();
      s.run(dt);
      s.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++s.calls;
    }
  }
  const std::vector<Stage>& stages() const { return stages_; }
  std::vector<Stage>& stages() { return stages_; }
  bool empty() const { return stages_.empty(); }
  std::size_t size() const { return stages_.size(); }
  void clear() { stages_.clear(); }
  bool has(std::string_view name) const {
    for (const Stage& s : stages_)
      if (s.name == name) return true;
    return false;
  }
  const Stage* find(std::string_view name) const {
    for (const Stage& s : stages_)
      if (s.name == name) return &s;
    return nullptr;
  }
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const Stage& s : stages_) out.push_back(s.name);
    return out;
  }
  // Seconds spent in the stages of this name (a stage may run twice a step: SPH's half step).
  double seconds(std::string_view name) const {
    double t = 0.0;
    for (const Stage& s : stages_)
      if (s.name == name) t += s.seconds;
    return t;
  }

 private:
  std::vector<Stage> stages_;
};

}  // namespace ringflow
