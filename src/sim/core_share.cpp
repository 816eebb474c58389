#include "sim/core_share.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <omp.h>

namespace ringflow {

CoreShare::CoreShare() : cores_(omp_get_num_procs()) {
  valid_ = read(busy_, total_, own_);
  when_ = std::chrono::steady_clock::now();
}

bool CoreShare::read(unsigned long long& busy, unsigned long long& total, double& own_seconds) const {
  std::FILE* f = std::fopen("/proc/stat", "r");
  if (!f) return false;
  unsigned long long user = 0, nice = 0, system = 0, idle = 0, iowait = 0, irq = 0, softirq = 0, steal = 0;
  const int got = std::fscanf(f, "cpu %llu %llu %llu %llu %llu %llu %llu %llu", &user, &nice, &system, &idle, &iowait,
                              &irq, &softirq, &steal);
  std::fclose(f);
  if (got < 4) return false;
  busy = user + nice + system + irq + softirq + steal;
  total = busy + idle + iowait;
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return false;
  own_seconds = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  return true;
}

bool CoreShare::others_busy(double& cores) {
  unsigned long long busy = 0, total = 0;
  double own = 0.0;
  const auto now = std::chrono::steady_clock::now();
  if (!read(busy, total, own)) return false;
  const double wall = std::chrono::duration<double>(now - when_).count();
  const bool usable = valid_ && total > total_ && wall > 0.05;
  if (usable) {
    const double machine = static_cast<double>(cores_) * static_cast<double>(busy - busy_) / static_cast<double>(total - total_);
    const double mine = (own - own_) / wall;
    cores = std::clamp(machine - mine, 0.0, static_cast<double>(cores_));
  }
  busy_ = busy;
  total_ = total;
  own_ = own;
  when_ = now;
  valid_ = true;
  return usable;
}

int threads_for_free_cores(double free, int most) {
  return std::clamp(static_cast<int>(std::floor(free + 0.3)), 1, std::max(1, most));
}

}  // namespace ringflow
