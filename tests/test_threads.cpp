// The thread count of a run without --threads follows the cores that other work leaves free
// (sim/core_share.hpp): measured against a process that keeps one core busy.
#include <gtest/gtest.h>
#include <omp.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "case_run.hpp"
#include "sim/core_share.hpp"

namespace ringflow {
namespace {

// A child process spinning on one core until killed.
struct BusyCore {
  pid_t pid;
  BusyCore() : pid(fork()) {
    if (pid == 0) {
      volatile unsigned long spin = 0;
      for (;;) spin = spin + 1;
    }
  }
  ~BusyCore() {
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
  }
};

TEST(Threads, TheTeamSizeCountsACoreFreeFromSeventyPerCentOn) {
  EXPECT_EQ(threads_for_free_cores(2.0, 2), 2);
  EXPECT_EQ(threads_for_free_cores(1.75, 2), 2);
  EXPECT_EQ(threads_for_free_cores(1.6, 2), 1);
  EXPECT_EQ(threads_for_free_cores(1.0, 2), 1);
  EXPECT_EQ(threads_for_free_cores(0.0, 2), 1);  // never none
  EXPECT_EQ(threads_for_free_cores(7.9, 4), 4);  // never more than asked
}

TEST(Threads, AProcessSpinningOnOneCoreIsMeasuredAsOneBusyCore) {
  if (omp_get_num_procs() < 2) GTEST_SKIP() << "needs two cores";
  CoreShare share;
  BusyCore busy;
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  double others = 0.0;
  ASSERT_TRUE(share.others_busy(others));
  // One core of the spinner, plus whatever else runs beside this test (ctest -j2: one more).
  EXPECT_GT(others, 0.8);
  EXPECT_LE(others, static_cast<double>(omp_get_num_procs()));
  // This process's own work is not counted as other work: with the machine full, the spinner and
  // this loop share it (and a parallel test, if any), and this loop's share is not "other".
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(300);
  volatile double x = 0.0;
  while (std::chrono::steady_clock::now() < until) x = x + 1.0;
  double again = 0.0;
  ASSERT_TRUE(share.others_busy(again));
  EXPECT_LT(again, static_cast<double>(omp_get_num_procs()) - 0.3);
}

TEST(Threads, ARunWithoutThreadsGivesACoreToOtherWorkAndReportsItAndAFixedCountIsKept) {
  if (omp_get_num_procs() < 2) GTEST_SKIP() << "needs two cores";
  BusyCore busy;
  // About 2 s of work: the team is resized every 0.5 s.
  const std::string scene = test::coarse_dam_break(0.008, 0.2);
  test::CaseRun automatic("threads_auto", scene);
  ASSERT_EQ(automatic.code, 0);
  const std::string s = automatic.summary();
  EXPECT_NE(s.find("\"mode\": \"auto\""), std::string::npos) << s;
  EXPECT_EQ(automatic.summary_number("fewest"), 1.0) << s;
  EXPECT_GE(automatic.summary_number("changes"), 1.0);
  EXPECT_LT(automatic.summary_number("mean"), automatic.summary_number("most"));
  EXPECT_EQ(automatic.summary_number("most"), static_cast<double>(omp_get_max_threads()));  // the caller's again

  // --threads 2: two threads throughout, whatever the load.
  const auto dir = test::temp_dir("threads_fixed");
  test::write_file(dir / "case.toml", test::coarse_dam_break(0.016, 0.2));
  RunOptions o;
  o.scene = dir / "case.toml";
  o.out_dir = dir / "out";
  o.threads = 2;
  o.quiet = true;
  ASSERT_EQ(run_case(o), 0);
  const std::string f = test::read_file(dir / "out" / "summary.json");
  EXPECT_NE(f.find("\"threads\": {\n    \"mode\": \"fixed\",\n    \"most\": 2"), std::string::npos) << f;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ringflow
