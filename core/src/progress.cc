#include "graspflow/core/progress.h"

#include <fmt/format.h>

#include <atomic>

namespace graspflow {
namespace {

std::atomic<Reporter*> installed_reporter{nullptr};

bool shows_progress() {
  const Reporter* reporter = installed_reporter.load();
  return reporter && reporter->shows_progress();
}

}  // namespace

Reporter* set_reporter(Reporter* reporter) { return installed_reporter.exchange(reporter); }

void notice(std::string_view source, std::string_view message) {
  if (Reporter* reporter = installed_reporter.load()) reporter->notice(source, message);
}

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
      display_(enabled && shows_progress()) {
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
  if (Reporter* reporter = installed_reporter.load())
    reporter->progress({label_, done(), total_, elapsed_s(), final});
}

void Progress::finish() {
  std::lock_guard lock(mutex_);
  if (display_ && !stopped_) draw(true);
  stopped_ = true;
  wake_.notify_all();
}

}  // namespace graspflow
