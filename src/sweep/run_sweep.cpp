// run_sweep: the points of a plan as `ringflow run` child processes, `jobs` at a time.
#include <fcntl.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <map>
#include <thread>

#include "core/types.hpp"
#include "io/json_reader.hpp"
#include "io/text_output.hpp"
#include "model/scene.hpp"
#include "sweep/sweep.hpp"

extern char** environ;

namespace ringflow::sweep {

namespace {

using Clock = std::chrono::steady_clock;

volatile std::sig_atomic_t g_sweep_signal = 0;
extern "C" void on_sweep_signal(int sig) { g_sweep_signal = sig; }

std::string clock_text(double seconds) {
  const long s = static_cast<long>(seconds + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}

struct Running {
  std::size_t point;
  Clock::time_point start;
};

// The last non-empty line of a point's run.log: the child's message on a failure.
std::string last_line(const std::filesystem::path& log) {
  std::FILE* f = std::fopen(log.c_str(), "r");
  if (!f) return "";
  std::string line, last;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, f)) {
    line = buf;
    while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
    if (!line.empty()) last = line;
  }
  std::fclose(f);
  return last;
}

// Why a point's run failed: its summary's status and message when it wrote one (unstable,
// interrupted), else the last line it printed (bad input, an error).
std::string failure_message(const std::filesystem::path& folder) {
  try {
    const toml::table summary = read_json_file(folder / "summary.json");
    const std::string status = summary["status"].value_or(std::string());
    if (!status.empty() && status != "ok") return status + ": " + summary["message"].value_or(std::string());
  } catch (const std::exception&) {
  }
  return last_line(folder / "run.log");
}

// A running point's own estimate of the time it has left, from the last progress line of its
// run.log ("t = ... elapsed E s  ETA X s"); negative when it has printed none yet.
double point_eta(const std::filesystem::path& log, double& fraction) {
  std::FILE* f = std::fopen(log.c_str(), "r");
  if (!f) return -1.0;
  std::fseek(f, 0, SEEK_END);
  const long size = std::ftell(f);
  std::fseek(f, std::max(0L, size - 600), SEEK_SET);
  char buf[640] = {0};
  const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
  std::fclose(f);
  const std::string tail(buf, n);
  const auto at = tail.rfind("t = ");
  if (at == std::string::npos) return -1.0;
  double t = 0.0, end = 0.0, eta = -1.0;
  const auto eta_at = tail.find("ETA ", at);
  if (std::sscanf(tail.c_str() + at, "t = %lf / %lf", &t, &end) != 2 || eta_at == std::string::npos) return -1.0;
  if (std::sscanf(tail.c_str() + eta_at, "ETA %lf", &eta) != 1) return -1.0;
  fraction = end > 0.0 ? t / end : 0.0;
  return eta;
}

std::filesystem::path plot_script(const std::filesystem::path& executable) {
  if (const char* env = std::getenv("RINGFLOW_PLOT_SWEEP")) return env;
  const auto installed = executable.parent_path() / ".." / "share" / "ringflow" / "plot_sweep.py";
  if (std::filesystem::exists(installed)) return installed;
#ifdef RINGFLOW_SOURCE_DIR
  const std::filesystem::path source = std::filesystem::path(RINGFLOW_SOURCE_DIR) / "scripts" / "plot_sweep.py";
  if (std::filesystem::exists(source)) return source;
#endif
  return {};
}

// One plot per varied key (scripts/plot_sweep.py with matplotlib); a missing Python or
// matplotlib costs the plots, never the sweep.
void make_plots(const SweepOptions& o) {
  const auto script = plot_script(o.executable);
  if (script.empty()) {
    std::fprintf(stderr, "sweep: warning: plots skipped (scripts/plot_sweep.py not found; set RINGFLOW_PLOT_SWEEP)\n");
    return;
  }
  const std::string python = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const auto log = o.out_dir / "plots.log";
  const std::string command = python + " '" + script.string() + "' '" + o.out_dir.string() + "' > '" + log.string() + "' 2>&1";
  const int status = std::system(command.c_str());
  if (status != 0)
    std::fprintf(stderr, "sweep: warning: plots skipped (%s failed, see %s)\n", script.c_str(), log.c_str());
  else if (!o.quiet)
    std::printf("sweep: plots %s/plot_*.png\n", o.out_dir.string().c_str());
}

}  // namespace

int run_sweep(const SweepOptions& o) {
  const SweepPlan& plan = o.plan;
  const std::string digest = scene_digest(plan.scene);

  // Threads: the node's cores shared by its ranks, then by the jobs; never more threads than cores.
  const int node_cores = o.cores > 0 ? o.cores : std::max(1u, std::thread::hardware_concurrency());
  const int rank_cores = std::max(1, node_cores / std::max(1, o.ranks_on_node));
  int jobs = std::max(1, o.jobs);
  if (jobs > rank_cores) {
    if (o.rank == 0)
      std::fprintf(stderr, "sweep: warning: --jobs %d is more than the %d cores this rank has; running %d at once\n", jobs,
                   rank_cores, rank_cores);
    jobs = rank_cores;
  }
  const int threads = std::max(1, rank_cores / jobs);

  if (o.list_only) {
    // The points and what a run of the sweep would do with each.
    for (const SweepPoint& p : plan.points) {
      PointRecord r;
      const bool has = read_record(o.out_dir / p.folder, r);
      const bool run = needs_run(p, plan, o.out_dir, digest, o.retry_failed);
      std::printf("%4zu  %-12s %-6s %s%s%s\n", p.index, has ? r.status.c_str() : "not_run", run ? "run" : "skip",
                  p.folder.c_str(), has && r.status != "ok" && !r.message.empty() ? "  " : "",
                  has && r.status != "ok" ? r.message.c_str() : "");
    }
    return 0;
  }
  // One sweep at a time in a folder: a second one (another terminal, a resubmitted job while the
  // first still runs) would run the same points twice. The lock dies with its process, so a
  // sweep killed with the machine leaves nothing to clean up. Rank 0 holds it for all ranks.
  int lock_fd = -1, locked_out = 0;
  if (o.rank == 0) {
    const auto lock_file = o.out_dir / ".sweep.lock";
    lock_fd = ::open(lock_file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);  // not inherited by the points
    if (lock_fd < 0 || ::flock(lock_fd, LOCK_EX | LOCK_NB) != 0) {
      const bool busy = lock_fd >= 0;
      if (lock_fd >= 0) ::close(lock_fd);
      lock_fd = -1;
      std::fprintf(stderr, "(command line): --out: %s %s; %s\n", busy ? "another sweep is running in" : "cannot lock",
                   o.out_dir.c_str(), busy ? "wait for it or use another folder" : std::strerror(errno));
      locked_out = 1;
    }
  }
  if (o.reduce_max(locked_out) != 0) return 2;  // every rank stops, not only rank 0
  // Which points still need a run: decided by every rank before any rank starts one.
  std::vector<std::size_t> pending;
  for (const SweepPoint& p : plan.points)
    if (needs_run(p, plan, o.out_dir, digest, o.retry_failed)) pending.push_back(p.index);
  o.barrier();
  const std::size_t skipped = plan.points.size() - pending.size();
  std::vector<std::size_t> mine;
  for (std::size_t k = 0; k < pending.size(); ++k)
    if (static_cast<int>(k % static_cast<std::size_t>(o.size)) == o.rank) mine.push_back(pending[k]);
  const std::string who = o.size > 1 ? "sweep[rank " + std::to_string(o.rank) + "]" : "sweep";
  if (!o.quiet) {
    if (o.rank == 0)
      std::printf("sweep: %zu points (%s of %zu keys), %zu finished before, %zu to run; %d rank%s x %d job%s x %d thread%s; %s\n",
                  plan.points.size(), plan.zip ? "zipped lists" : "grid", plan.varied.size(), skipped, pending.size(),
                  o.size, o.size > 1 ? "s" : "", jobs, jobs > 1 ? "s" : "", threads, threads > 1 ? "s" : "",
                  o.out_dir.string().c_str());
    std::fflush(stdout);
  }

  g_sweep_signal = 0;
  const auto previous_int = std::signal(SIGINT, on_sweep_signal);
  const auto previous_term = std::signal(SIGTERM, on_sweep_signal);

  std::map<pid_t, Running> running;
  std::size_t next = 0, done = 0, failed = 0;
  double finished_seconds = 0.0;
  bool forwarded = false;
  auto last_progress = Clock::now();
  const auto sweep_start = Clock::now();

  auto finish = [&](std::size_t index, int exit_code, double seconds, const std::string& message) {
    const SweepPoint& p = plan.points[index];
    PointRecord r;
    r.exit_code = exit_code;
    r.status = status_of_exit(exit_code);
    r.message = message;
    r.wall_time_s = seconds;
    r.scene_digest = digest;
    r.overrides = plan.overrides_of(p);
    write_record(o.out_dir / p.folder, r);
    if (r.status != "interrupted") {
      ++done;
      finished_seconds += seconds;
      if (r.status != "ok") ++failed;
    }
    // The table follows the sweep (rank 0 reads every rank's records): a look at it mid-sweep, or
    // after the machine died, shows every point finished so far.
    if (o.rank == 0) write_sweep_csv(plan, o.out_dir);
    if (!o.quiet || r.status != "ok") {
      std::printf("%s: %s: %s (exit %d, %.1f s)%s%s\n", who.c_str(), p.folder.c_str(), r.status.c_str(), exit_code, seconds,
                  r.status == "ok" ? "" : ": ", r.status == "ok" ? "" : message.c_str());
      std::fflush(stdout);
    }
  };

  auto start = [&](std::size_t index) {
    const SweepPoint& p = plan.points[index];
    const auto folder = o.out_dir / p.folder;
    std::error_code ec;
    std::filesystem::create_directories(folder, ec);
    // A rerun point's earlier summary would speak for this run if it crashed before writing one.
    for (const char* stale : {"sweep_point.toml", "summary.json"}) std::filesystem::remove(folder / stale, ec);
    const std::vector<std::string> overrides = plan.overrides_of(p);
    // The point's scene, checked and written resolved before its run; a bad one is recorded
    // as exit 2 without starting a process.
    try {
      const Scene scene = load_scene(plan.scene, overrides);
      write_text_atomically(folder / "scene.toml", resolved_scene_toml(scene));
    } catch (const InputError& e) {
      finish(index, 2, 0.0, e.what());
      return;
    }
    std::vector<std::string> args = {o.executable.string(), "run", plan.scene.string(), "--out", folder.string(),
                                     "--threads", std::to_string(threads)};  // progress lines into run.log
    for (const auto& ov : overrides) {
      args.push_back("--set");
      args.push_back(ov);
    }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    const std::string log = (folder / "run.log").string();
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    pid_t pid = 0;
    const int err = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (err != 0) {
      finish(index, 1, 0.0, std::string("cannot start ") + argv[0] + ": " + std::strerror(err));
      return;
    }
    running[pid] = Running{index, Clock::now()};
  };

  auto progress = [&](bool force) {
    if (o.quiet) return;
    const auto now = Clock::now();
    if (!force && now - last_progress < std::chrono::seconds(30)) return;
    last_progress = now;
    const std::size_t waiting = mine.size() - next;
    // Time left: the running points' own estimates, and for each waiting point the mean time of
    // the finished ones (or, before any has finished, the running points' projected totals).
    double running_left = 0.0, projected = 0.0;
    int estimated = 0;
    std::string fractions;
    for (const auto& [pid, r] : running) {
      double fraction = 0.0;
      const double eta = point_eta(o.out_dir / plan.points[r.point].folder / "run.log", fraction);
      if (eta < 0.0) continue;
      running_left += eta;
      projected += std::chrono::duration<double>(now - r.start).count() + eta;
      ++estimated;
      char f[16];
      std::snprintf(f, sizeof f, "%s%.0f%%", fractions.empty() ? "" : " ", 100.0 * fraction);
      fractions += f;
    }
    const double mean = done > 0 ? finished_seconds / static_cast<double>(done) : estimated > 0 ? projected / estimated : -1.0;
    const bool known = mean >= 0.0 && estimated == static_cast<int>(running.size());
    const std::string eta = known ? clock_text((running_left + mean * static_cast<double>(waiting)) / jobs) : "unknown";
    std::printf("%s: %zu/%zu done (%zu failed), %zu running%s%s%s, %zu waiting; elapsed %s, about %s left\n", who.c_str(),
                done, mine.size(), failed, running.size(), fractions.empty() ? "" : " (at ", fractions.c_str(),
                fractions.empty() ? "" : ")", waiting,
                clock_text(std::chrono::duration<double>(now - sweep_start).count()).c_str(), eta.c_str());
    std::fflush(stdout);
  };

  while (true) {
    if (g_sweep_signal && !forwarded) {
      // The children finish their step and write their last frame (exit 130, then rerun on resume).
      for (const auto& [pid, r] : running) kill(pid, SIGINT);
      forwarded = true;
      std::printf("%s: stopping: waiting for %zu running point%s to write their last frame\n", who.c_str(), running.size(),
                  running.size() == 1 ? "" : "s");
      std::fflush(stdout);
    }
    while (!g_sweep_signal && running.size() < static_cast<std::size_t>(jobs) && next < mine.size()) start(mine[next++]);
    if (running.empty() && (g_sweep_signal || next >= mine.size())) break;
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0 && running.count(pid)) {
      const Running r = running[pid];
      running.erase(pid);
      const double seconds = std::chrono::duration<double>(Clock::now() - r.start).count();
      int exit_code = 1;
      std::string message;
      if (WIFEXITED(status)) exit_code = WEXITSTATUS(status);
      else if (WIFSIGNALED(status)) {
        const int sig = WTERMSIG(status);
        exit_code = (sig == SIGINT || sig == SIGTERM) ? 130 : 128 + sig;
        message = std::string("killed by signal ") + std::to_string(sig);
      }
      if (exit_code != 0 && message.empty()) message = failure_message(o.out_dir / plan.points[r.point].folder);
      if (exit_code == 0) message = "completed";
      finish(r.point, exit_code, seconds, message);
      progress(true);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      progress(false);
    }
  }
  std::signal(SIGINT, previous_int);
  std::signal(SIGTERM, previous_term);

  int code = g_sweep_signal ? 130 : (failed > 0 ? 4 : 0);
  code = o.reduce_max(code == 130 ? 1000 : code);  // interrupted outranks a failure across ranks
  if (code == 1000) code = 130;
  if (o.rank == 0) {
    // sweep.csv from every point's record and summary: the finished points of earlier runs too.
    write_sweep_csv(plan, o.out_dir);
    std::size_t ok = 0, bad = 0, missing = 0;
    for (const SweepPoint& p : plan.points) {
      PointRecord r;
      if (!read_record(o.out_dir / p.folder, r) || r.status == "interrupted") ++missing;
      else if (r.status == "ok") ++ok;
      else ++bad;
    }
    if (code != 130 && o.plots) make_plots(o);
    std::printf("sweep: %zu ok, %zu failed, %zu not finished; %s/sweep.csv (wall %s)\n", ok, bad, missing,
                o.out_dir.string().c_str(),
                clock_text(std::chrono::duration<double>(Clock::now() - sweep_start).count()).c_str());
    if (code == 0 && bad > 0) code = 4;  // failures recorded by an earlier run of the sweep
  }
  if (lock_fd >= 0) ::close(lock_fd);
  return code;
}

}  // namespace ringflow::sweep
