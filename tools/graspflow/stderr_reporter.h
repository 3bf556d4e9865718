// The command's Reporter (core/progress.h): notices as lines on stderr ("label: ...: relabeling
// it"), and progress redrawn in place on stderr, only when stderr is a terminal (logs and CI stay
// clean). Installed once, in main().
#pragma once

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <mutex>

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
  bool shows_progress() const override { return terminal_; }
  void progress(const ProgressState& s) override {
    const std::lock_guard lock(mutex_);
    const double rate = s.elapsed_s > 0 ? static_cast<double>(s.done) / s.elapsed_s : 0.0;
    const double eta =
        rate > 0 ? static_cast<double>(s.total - std::min(s.done, s.total)) / rate : -1;
    fmt::print(stderr, "\r{}  {}/{}  {:.0f}/s  {} {}\033[K{}", s.label, s.done, s.total, rate,
               s.final ? "took" : "ETA", format_duration(s.final ? s.elapsed_s : eta),
               s.final ? "\n" : "");
    std::fflush(stderr);
    drawing_ = !s.final;
  }

 private:
  const bool terminal_ = ::isatty(STDERR_FILENO) != 0;
  std::mutex mutex_;
  bool drawing_ = false;
};

// Makes the process's library reports go to stderr.
inline void install_stderr_reporter() {
  static StderrReporter reporter;
  set_reporter(&reporter);
}

}  // namespace graspflow::cli
