#include "graspflow/core/progress.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>

#include "graspflow/core/error.h"

namespace graspflow {
namespace {

std::atomic<Reporter*> installed_reporter{nullptr};
std::atomic<std::uint64_t> next_progress_id{1};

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

std::string format_progress(const ProgressState& s) {
  const double rate = s.elapsed_s > 0 ? static_cast<double>(s.done) / s.elapsed_s : 0.0;
  const double eta =
      rate > 0 ? static_cast<double>(s.total - std::min(s.done, s.total)) / rate : -1;
  std::string line =
      fmt::format("{}  {}/{}  {:.0f}/s  {} {}", s.label, s.done, s.total, rate,
                  s.final ? "took" : "ETA", format_duration(s.final ? s.elapsed_s : eta));
  for (const auto& [name, count] : s.tallies) line += fmt::format("  {} {}", name, count);
  return line;
}

Progress::Progress(std::string label, std::uint64_t total, bool enabled)
    : id_(next_progress_id.fetch_add(1)),
      label_(std::move(label)),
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

void Progress::set_tallies(std::vector<std::string> names) {
  if (names.size() > kMaxTallies)
    fail("Progress::set_tallies", "{} tallies, at most {}", names.size(), kMaxTallies);
  std::lock_guard lock(mutex_);
  tally_names_ = std::move(names);
}

void Progress::set_label(std::string label) {
  std::lock_guard lock(mutex_);
  label_ = std::move(label);
}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::draw(bool final) {
  Reporter* reporter = installed_reporter.load();
  if (!reporter) return;
  ProgressState state{id_, label_, done(), total_, elapsed_s(), final, {}};
  for (std::size_t k = 0; k < tally_names_.size(); ++k)
    state.tallies.emplace_back(tally_names_[k], tallies_[k].load(std::memory_order_relaxed));
  reporter->progress(state);
}

void Progress::finish() {
  std::lock_guard lock(mutex_);
  if (display_ && !stopped_) draw(true);
  stopped_ = true;
  wake_.notify_all();
}

}  // namespace graspflow
