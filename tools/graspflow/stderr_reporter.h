// The command's Reporter (core/progress.h): notices as lines on stderr ("label: ...: relabeling
// it"), and progress: redrawn in place when stderr is a terminal; in a log (a cluster job's,
// CI's), one line every GRASPFLOW_PROGRESS_INTERVAL_S seconds (default 60, 0 = none) and a last
// line when the work ends, so short work leaves a log as it was. Installed once, in main().
#pragma once

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>

#include "graspflow/core/progress.h"

namespace graspflow::cli {

class StderrReporter final : public Reporter {
 public:
  void notice(std::string_view source, std::string_view message) override {
    const std::lock_guard lock(mutex_);
    if (drawing_) std::fputs("\r\033[K", stderr);  // the notice replaces the progress line
    if (source.empty())
      fmt::print(stderr, "{}\n", message);
    else
      fmt::print(stderr, "{}: {}\n", source, message);
    std::fflush(stderr);
  }
  bool shows_progress() const override { return terminal_ || log_interval_s_ > 0; }
  void progress(const ProgressState& s) override {
    const std::lock_guard lock(mutex_);
    if (terminal_) {
      fmt::print(stderr, "\r{}\033[K{}", format_progress(s), s.final ? "\n" : "");
      drawing_ = !s.final;
    } else {
      if (s.id != log_id_) {  // new work
        log_id_ = s.id;
        logged_at_s_ = 0;
        logged_ = false;
      }
      if (s.final ? !logged_ : s.elapsed_s - logged_at_s_ < log_interval_s_) return;
      fmt::print(stderr, "{}\n", format_progress(s));
      logged_at_s_ = s.elapsed_s;
      logged_ = true;
    }
    std::fflush(stderr);
  }

 private:
  static double interval_from_environment() {
    const char* text = std::getenv("GRASPFLOW_PROGRESS_INTERVAL_S");
    if (!text || !*text) return 60;
    char* end = nullptr;
    const double seconds = std::strtod(text, &end);
    if (*end == '\0' && seconds >= 0) return seconds;
    fmt::print(
        stderr,
        "graspflow: GRASPFLOW_PROGRESS_INTERVAL_S='{}' is not a number of seconds >= 0; using 60\n",
        text);
    return 60;
  }

  const bool terminal_ = ::isatty(STDERR_FILENO) != 0;
  const double log_interval_s_ = interval_from_environment();
  std::mutex mutex_;
  bool drawing_ = false;
  std::uint64_t log_id_ = 0;  // the work the log lines are about
  double logged_at_s_ = 0;
  bool logged_ = false;
};

// Makes the process's library reports go to stderr.
inline void install_stderr_reporter() {
  static StderrReporter reporter;
  set_reporter(&reporter);
}

}  // namespace graspflow::cli
