// Work that may crash or hang (third-party parsers, mesh repair on a bad mesh), run in child
// processes so that a segfault, an abort or an endless loop costs one job, not the run.
//
// Each job is a function run in a fork of this process (no exec: no start-up cost, the parent's
// loaded libraries and read-only data shared copy-on-write), at most `parallel` at once, each
// killed (SIGKILL) once it has run `timeout_s`. A job reports back only through what it writes
// (files); the parent learns its exit status, its signal or its timeout, and its duration. A
// child is killed when the parent dies (Linux PR_SET_PDEATHSIG), so a killed run leaves no
// workers behind.
//
// Fork from a thread that holds no locks, and with no other threads doing work that the children
// need: a forked child has only the forking thread, and a lock another thread held stays locked
// in the child. The children must not use TBB or other thread pools the parent started.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace graspflow {

struct ChildOutcome {
  enum class Kind { kExited, kSignaled, kTimedOut };
  Kind kind = Kind::kExited;
  int exit_code = 0;  // Kind::kExited
  int signal = 0;     // Kind::kSignaled (the signal's number)
  double seconds = 0;

  bool ok() const { return kind == Kind::kExited && exit_code == 0; }
};

// "exit 0", "exit 3", "killed by signal 11 (Segmentation fault)", "timed out after 5 s".
std::string describe(const ChildOutcome& outcome, double timeout_s);

// Runs job(i) for i in [0, count) in child processes, at most `parallel` at a time, in order of
// i; the child's exit status is job's return value (an exception escaping job exits with 70).
// on_done(i, outcome) runs in the parent as each child ends, in the order they end. Throws Error
// if a child cannot be started. `max_memory_bytes` > 0 caps what each child may allocate beyond
// what it inherits (its address space, RLIMIT_AS): an allocation past it fails (std::bad_alloc)
// instead of taking the machine's memory.
void run_in_child_processes(std::size_t count, int parallel, double timeout_s,
                            std::uint64_t max_memory_bytes,
                            const std::function<int(std::size_t)>& job,
                            const std::function<void(std::size_t, const ChildOutcome&)>& on_done);

// Runs the program argv[0] (a path, not searched in PATH) with arguments argv[1..] and waits
// for it. Its stdout and stderr, interleaved, are returned in `output`. Throws Error if it cannot
// be started.
struct ProgramResult {
  ChildOutcome outcome;
  std::string output;
};
ProgramResult run_program(const std::vector<std::string>& argv);

// Runs /usr/bin/python3 SCRIPT ARGS... (Debian's python3, with its packages: matplotlib, h5py),
// failing with `where`, the command, its exit status and its output when it does not succeed,
// and saying to run tools/install-deps when python3 or the script is missing.
void run_python_script(const std::string& where, const std::string& script,
                       const std::vector<std::string>& args);

}  // namespace graspflow
