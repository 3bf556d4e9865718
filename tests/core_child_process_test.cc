// Child processes (core/child_process.h): what a crashing, hanging or greedy job does to the run.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <map>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "graspflow/core/child_process.h"
#include "graspflow/core/error.h"
#include "test_support.h"

namespace graspflow {
namespace {

using Kind = ChildOutcome::Kind;

TEST(ChildProcesses, EachJobsExitSignalOrTimeoutComesBackAndTheRunGoesOn) {
  std::map<std::size_t, ChildOutcome> outcomes;
  run_in_child_processes(
      5, 3, 1.0, 0,
      [](std::size_t i) -> int {
        switch (i) {
          case 0:
            return 0;
          case 1:
            return 3;
          case 2:
            signal(SIGSEGV, SIG_DFL);  // a sanitizer's own handler would exit instead
            raise(SIGSEGV);
            return 0;
          case 3:
            for (;;) pause();  // hangs until killed
          default:
            throw std::runtime_error("escapes the job");
        }
      },
      [&](std::size_t i, const ChildOutcome& o) { outcomes[i] = o; });
  ASSERT_EQ(outcomes.size(), 5u);
  EXPECT_TRUE(outcomes[0].ok());
  EXPECT_EQ(outcomes[1].kind, Kind::kExited);
  EXPECT_EQ(outcomes[1].exit_code, 3);
  EXPECT_FALSE(outcomes[1].ok());
  EXPECT_EQ(outcomes[2].kind, Kind::kSignaled);
  EXPECT_EQ(outcomes[2].signal, SIGSEGV);
  EXPECT_EQ(outcomes[3].kind, Kind::kTimedOut);
  EXPECT_GE(outcomes[3].seconds, 1.0);
  EXPECT_EQ(outcomes[4].exit_code, 70);
  EXPECT_EQ(describe(outcomes[2], 1.0).find("killed by signal 11"), 0u)
      << describe(outcomes[2], 1.0);
  EXPECT_EQ(describe(outcomes[3], 1.0), "timed out after 1 s");
}

TEST(ChildProcesses, NoMoreThanParallelRunAtOnce) {
  // Every job writes a start mark (lower case) and, just before it exits, an end mark (upper
  // case) to one pipe: the sequence shows how many ran at once.
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  std::size_t done = 0;
  run_in_child_processes(
      6, 2, 10.0, 0,
      [&](std::size_t i) -> int {
        const char start = static_cast<char>('a' + i), end = static_cast<char>('A' + i);
        if (write(fds[1], &start, 1) != 1) return 1;
        usleep(100000);
        return write(fds[1], &end, 1) == 1 ? 0 : 1;
      },
      [&](std::size_t, const ChildOutcome& o) {
        EXPECT_TRUE(o.ok());
        ++done;
      });
  close(fds[1]);
  std::string marks(12, ' ');
  ASSERT_EQ(read(fds[0], marks.data(), 12), 12);
  close(fds[0]);
  EXPECT_EQ(done, 6u);
  int running = 0, most = 0;
  for (char c : marks) {
    running += std::islower(static_cast<unsigned char>(c)) ? 1 : -1;
    most = std::max(most, running);
  }
  EXPECT_EQ(most, 2) << marks;
  // Started in order of index: the first two to start are jobs 0 and 1 (in either order, as
  // the scheduler runs them).
  EXPECT_TRUE(marks.substr(0, 2) == "ab" || marks.substr(0, 2) == "ba") << marks;
}

// Not in the sanitizer build: AddressSanitizer's allocator aborts under RLIMIT_AS instead of
// throwing, and reserves terabytes of shadow memory that the cap counts.
#if !defined(__SANITIZE_ADDRESS__)
TEST(ChildProcesses, AMemoryCapTurnsAHugeAllocationIntoBadAlloc) {
  ChildOutcome outcome;
  run_in_child_processes(
      1, 1, 30.0, 64ull << 20,
      [](std::size_t) -> int {
        try {
          std::vector<char> big(1ull << 30, 1);  // 1 GiB, over the 64 MiB cap
          return big[12345] == 1 ? 1 : 2;
        } catch (const std::bad_alloc&) {
          return 9;
        }
      },
      [&](std::size_t, const ChildOutcome& o) { outcome = o; });
  EXPECT_EQ(outcome.kind, Kind::kExited);
  EXPECT_EQ(outcome.exit_code, 9);
}
#endif

TEST(ChildProcesses, BadArgumentsAreErrors) {
  auto job = [](std::size_t) { return 0; };
  auto done = [](std::size_t, const ChildOutcome&) {};
  EXPECT_THROW_MESSAGE(run_in_child_processes(1, 0, 1.0, 0, job, done),
                       "parallel must be at least 1", "got 0");
  EXPECT_THROW_MESSAGE(run_in_child_processes(1, 1, 0.0, 0, job, done), "timeout must be positive",
                       "got 0");
}

TEST(ChildProcesses, AProgramsExitStatusAndBothStreamsComeBack) {
  const ProgramResult r =
      run_program({"/bin/sh", "-c", "echo to-stdout; echo to-stderr >&2; exit 3"});
  EXPECT_EQ(r.outcome.kind, Kind::kExited);
  EXPECT_EQ(r.outcome.exit_code, 3);
  EXPECT_CONTAINS(r.output, "to-stdout");
  EXPECT_CONTAINS(r.output, "to-stderr");
  const ProgramResult killed = run_program({"/bin/sh", "-c", "kill -9 $$"});
  EXPECT_EQ(killed.outcome.kind, Kind::kSignaled);
  EXPECT_EQ(killed.outcome.signal, SIGKILL);
  ASSERT_THROW_MESSAGE(run_program({"/nonexistent/program"}), "/nonexistent/program");
  EXPECT_THROW_MESSAGE(run_program({}), "no program given");
}

}  // namespace
}  // namespace graspflow
