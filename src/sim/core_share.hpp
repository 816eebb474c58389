#pragma once
// How many cores other work leaves this run, measured while it runs: the machine's busy time
// (/proc/stat) less this process's own (getrusage), over the time since the last sample. A run
// without --threads follows it (sim/observers.hpp: AdaptiveThreads): an OpenMP team larger than
// the free cores waits at every barrier for a thread the scheduler has put aside (the 2D dam
// break with `yes > /dev/null` on the other core of two: 3.3-3.6x slower with 2 threads than
// alone, 1.2x with 1).
#include <chrono>

namespace ringflow {

class CoreShare {
 public:
  CoreShare();
  // The cores busy with other work since the last call (or construction), in cores (0 .. the
  // machine's count); false when /proc/stat cannot be read or too little time has passed.
  bool others_busy(double& cores);
  int cores() const { return cores_; }

 private:
  bool read(unsigned long long& busy, unsigned long long& total, double& own_seconds) const;
  int cores_;
  unsigned long long busy_ = 0, total_ = 0;
  double own_ = 0.0;
  std::chrono::steady_clock::time_point when_;
  bool valid_ = false;
};

// The team size for `free` cores (others_busy subtracted from the cores), between 1 and `most`:
// a core counts as free once 70 % of it is (a shell or a monitor's few per cent leave it free).
int threads_for_free_cores(double free, int most);

}  // namespace ringflow
