#include "graspflow/core/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

namespace graspflow {

std::string format_duration(double seconds) {
  if (!(seconds >= 0) || seconds > 1e7) return "--";
  const auto s = static_cast<long>(seconds + 0.5);
  if (s >= 3600) return fmt::format("{}h{:02}m", s / 3600, (s % 3600) / 60);
  if (s >= 60) return fmt::format("{}m{:02}s", s / 60, s % 60);
  return fmt::format("{}s", s);
}

Progress::Progress(std::string label, std::uint64_t total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      start_(std::chrono::steady_clock::now()),
      display_(enabled && ::isatty(STDERR_FILENO)) {
  if (!display_) return;
  thread_ = std::thread([this] {
    std::unique_lock lock(mutex_);
    while (!stopped_) {
      wake_.wait_for(lock, std::chrono::milliseconds(500));
      if (!stopped_) draw(false);
    }
  });
}

Progress::~Progress() {
  {
    std::lock_guard lock(mutex_);
    stopped_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void Progress::set_label(std::string label) {
  std::lock_guard lock(mutex_);
  label_ = std::move(label);
}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::draw(bool final) {
  const std::uint64_t done = this->done();
  const double elapsed = elapsed_s();
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  const double eta = rate > 0 ? static_cast<double>(total_ - std::min(done, total_)) / rate : -1;
  std::fprintf(stderr, "\r%s  %llu/%llu  %.0f/s  %s %s\033[K%s", label_.c_str(),
               static_cast<unsigned long long>(done), static_cast<unsigned long long>(total_), rate,
               final ? "took" : "ETA", format_duration(final ? elapsed : eta).c_str(),
               final ? "\n" : "");
  std::fflush(stderr);
}

void Progress::finish() {
  std::lock_guard lock(mutex_);
  if (display_ && !stopped_) draw(true);
  stopped_ = true;
  wake_.notify_all();
}

}  // namespace graspflow
