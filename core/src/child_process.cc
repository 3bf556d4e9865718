#include "graspflow/core/child_process.h"

#include <fmt/format.h>
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "graspflow/core/error.h"

namespace graspflow {

std::string describe(const ChildOutcome& outcome, double timeout_s) {
  switch (outcome.kind) {
    case ChildOutcome::Kind::kExited:
      return fmt::format("exit {}", outcome.exit_code);
    case ChildOutcome::Kind::kSignaled:
      return fmt::format("killed by signal {} ({})", outcome.signal, strsignal(outcome.signal));
    case ChildOutcome::Kind::kTimedOut:
      return fmt::format("timed out after {:g} s", timeout_s);
  }
  return "unknown";
}

namespace {

// Caps the address space at its current size plus `extra` bytes.
void limit_memory(std::uint64_t extra) {
  unsigned long long pages = 0;
  if (std::FILE* statm = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(statm, "%llu", &pages) != 1) pages = 0;
    std::fclose(statm);
  }
  const std::uint64_t now = pages * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
  const rlimit limit{now + extra, now + extra};
  setrlimit(RLIMIT_AS, &limit);
}

}  // namespace

void run_in_child_processes(std::size_t count, int parallel, double timeout_s,
                            std::uint64_t max_memory_bytes,
                            const std::function<int(std::size_t)>& job,
                            const std::function<void(std::size_t, const ChildOutcome&)>& on_done) {
  if (parallel < 1) fail("run_in_child_processes", "parallel must be at least 1, got {}", parallel);
  if (!(timeout_s > 0))
    fail("run_in_child_processes", "timeout must be positive, got {}", timeout_s);
  using Clock = std::chrono::steady_clock;
  struct Running {
    pid_t pid;
    std::size_t index;
    Clock::time_point start;
    bool killed;
  };
  std::vector<Running> running;
  std::size_t next = 0;
  const auto timeout = std::chrono::duration<double>(timeout_s);
  while (next < count || !running.empty()) {
    while (next < count && static_cast<int>(running.size()) < parallel) {
      // Unflushed output would be written twice, once by each process.
      std::fflush(stdout);
      std::fflush(stderr);
      const pid_t parent = getpid();
      const pid_t pid = fork();
      if (pid < 0) fail("run_in_child_processes", "fork failed: {}", std::strerror(errno));
      if (pid == 0) {
        // A child outlives a killed parent by no more than this: it would hold the parent's
        // locks (inherited descriptors) and write into its outputs.
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent) _exit(71);  // the parent died before prctl
        int code = 70;
        if (max_memory_bytes > 0) limit_memory(max_memory_bytes);
        try {
          code = job(next);
        } catch (...) {
        }
        std::fflush(stdout);
        std::fflush(stderr);
        _exit(code);  // no atexit handlers or static destructors of the parent's state
      }
      running.push_back({pid, next++, Clock::now(), false});
    }
    bool reaped = false;
    for (std::size_t k = 0; k < running.size();) {
      Running& r = running[k];
      int status = 0;
      const pid_t done = waitpid(r.pid, &status, WNOHANG);
      if (done == 0) {
        if (!r.killed && Clock::now() - r.start > timeout) {
          kill(r.pid, SIGKILL);
          r.killed = true;
        }
        ++k;
        continue;
      }
      if (done < 0 && errno == EINTR) continue;
      ChildOutcome outcome;
      outcome.seconds = std::chrono::duration<double>(Clock::now() - r.start).count();
      if (done < 0)
        fail("run_in_child_processes", "waitpid({}) failed: {}", r.pid, std::strerror(errno));
      if (r.killed) {
        outcome.kind = ChildOutcome::Kind::kTimedOut;
      } else if (WIFSIGNALED(status)) {
        outcome.kind = ChildOutcome::Kind::kSignaled;
        outcome.signal = WTERMSIG(status);
      } else {
        outcome.exit_code = WEXITSTATUS(status);
      }
      const std::size_t index = r.index;
      running.erase(running.begin() + static_cast<std::ptrdiff_t>(k));
      reaped = true;
      try {
        on_done(index, outcome);
      } catch (...) {
        for (const Running& other : running) kill(other.pid, SIGKILL);
        for (const Running& other : running) waitpid(other.pid, nullptr, 0);
        throw;
      }
    }
    if (!reaped && !running.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

ProgramResult run_program(const std::vector<std::string>& argv) {
  if (argv.empty()) fail("run_program", "no program given");
  // The program's stdout and stderr go to one pipe, read until it exits.
  int fds[2];
  if (::pipe(fds) != 0) fail("run_program", "pipe: {}", std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  posix_spawn_file_actions_addclose(&actions, fds[1]);
  std::vector<std::string> args = argv;
  std::vector<char*> c_args;
  for (std::string& a : args) c_args.push_back(a.data());
  c_args.push_back(nullptr);
  const auto start = std::chrono::steady_clock::now();
  pid_t pid = 0;
  const int spawn_error =
      posix_spawn(&pid, args[0].c_str(), &actions, nullptr, c_args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  if (spawn_error != 0) {
    ::close(fds[0]);
    fail("run_program", "cannot start {}: {}", argv[0], std::strerror(spawn_error));
  }
  ProgramResult result;
  char buffer[4096];
  for (;;) {
    const ssize_t got = ::read(fds[0], buffer, sizeof buffer);
    if (got > 0) {
      result.output.append(buffer, static_cast<std::size_t>(got));
    } else if (got == 0 || errno != EINTR) {
      break;
    }
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  result.outcome.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (WIFEXITED(status)) {
    result.outcome.exit_code = WEXITSTATUS(status);
  } else {
    result.outcome.kind = ChildOutcome::Kind::kSignaled;
    result.outcome.signal = WTERMSIG(status);
  }
  return result;
}

void run_python_script(const std::string& where, const std::string& script,
                       const std::vector<std::string>& args) {
  constexpr const char* python = "/usr/bin/python3";
  if (::access(python, X_OK) != 0) fail(where, "{} is missing: run tools/install-deps", python);
  if (!std::filesystem::is_regular_file(script)) fail(where, "script {} not found", script);
  std::vector<std::string> argv{python, script};
  argv.insert(argv.end(), args.begin(), args.end());
  const ProgramResult r = run_program(argv);
  if (r.outcome.ok()) return;
  std::string command;
  for (const std::string& a : argv) command += (command.empty() ? "" : " ") + a;
  const std::string how = r.outcome.kind == ChildOutcome::Kind::kExited
                              ? fmt::format("exit status {}", r.outcome.exit_code)
                              : describe(r.outcome, 0);
  fail(where, "{} failed ({}): {}", command, how, r.output);
}

}  // namespace graspflow
